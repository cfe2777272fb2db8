// Error reporting without exceptions across module boundaries: Status and Expected<T>.
#pragma once

#include <cassert>
#include <optional>
#include <string>
#include <utility>
#include <variant>

namespace activelight {

// Success, or a failure with a message a user can act on.
class [[nodiscard]] Status {
public:
    Status() = default;
    static Status ok() { return {}; }
    static Status error(std::string message) { return Status(std::move(message)); }

    bool isOk() const { return !message_.has_value(); }
    explicit operator bool() const { return isOk(); }
    // The failure's message; empty when ok.
    const std::string& message() const
    {
        static const std::string empty;
        return message_ ? *message_ : empty;
    }

private:
    explicit Status(std::string message) : message_(std::move(message)) {}
    std::optional<std::string> message_;
};

// A value, or the Status saying why there is none.
template <typename T>
class [[nodiscard]] Expected {
public:
    Expected(T value) : state_(std::move(value)) {}  // NOLINT(google-explicit-constructor)
    Expected(Status error) : state_(std::move(error))  // NOLINT(google-explicit-constructor)
    {
        assert(!std::get<Status>(state_).isOk() && "Expected built from an ok Status");
    }

    bool hasValue() const { return std::holds_alternative<T>(state_); }
    explicit operator bool() const { return hasValue(); }

    T& value() & { return std::get<T>(state_); }
    const T& value() const& { return std::get<T>(state_); }
    T&& value() && { return std::get<T>(std::move(state_)); }
    T* operator->() { return &value(); }
    const T* operator->() const { return &value(); }
    T& operator*() & { return value(); }
    const T& operator*() const& { return value(); }

    // The error; an ok Status when a value is held.
    Status status() const { return hasValue() ? Status::ok() : std::get<Status>(state_); }
    const std::string& error() const
    {
        static const std::string empty;
        return hasValue() ? empty : std::get<Status>(state_).message();
    }

private:
    std::variant<T, Status> state_;
};

}  // namespace activelight
