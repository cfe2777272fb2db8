// Adapters between the vision value types and the wire schema.
#include "activelight/agent/pipeline.h"

#include <cerrno>
#include <cstdlib>

namespace activelight::agent {

namespace {

proto::ObstacleKind toProto(vision::ObstacleKind kind)
{
    switch (kind) {
        case vision::ObstacleKind::Positive:
            return proto::OBSTACLE_KIND_POSITIVE;
        case vision::ObstacleKind::Negative:
            return proto::OBSTACLE_KIND_NEGATIVE;
        case vision::ObstacleKind::None:
            break;
    }
    return proto::OBSTACLE_KIND_NONE;
}

proto::DotState toProto(vision::DotState state)
{
    switch (state) {
        case vision::DotState::Found:
            return proto::DOT_STATE_FOUND;
        case vision::DotState::Missing:
            return proto::DOT_STATE_MISSING;
        case vision::DotState::Interpolated:
            return proto::DOT_STATE_INTERPOLATED;
        case vision::DotState::Weak:
            return proto::DOT_STATE_WEAK;
    }
    return proto::DOT_STATE_UNSPECIFIED;
}

void fillDots(const vision::DotGrid& dots, proto::DotGrid& out)
{
    const std::size_t n = static_cast<std::size_t>(std::max(0, dots.rows * dots.cols));
    if (n == 0) {
        return;
    }
    out.set_rows(static_cast<std::uint32_t>(dots.rows));
    out.set_cols(static_cast<std::uint32_t>(dots.cols));
    out.set_metric(dots.metric);
    for (std::size_t i = 0; i < n; ++i) {
        out.add_height(i < dots.height.size() ? dots.height[i] : 0.0F);
        out.add_state(i < dots.state.size() ? toProto(dots.state[i]) : proto::DOT_STATE_UNSPECIFIED);
        const cv::Point2f ref = i < dots.reference.size() ? dots.reference[i] : cv::Point2f();
        const cv::Point2f mea = i < dots.measured.size() ? dots.measured[i] : ref;
        out.add_ref_x(ref.x);
        out.add_ref_y(ref.y);
        out.add_x(mea.x);
        out.add_y(mea.y);
        out.add_hazard(i < dots.hazard.size() && dots.hazard[i] != 0);
    }
}

}  // namespace

proto::Detection toProto(const vision::Detection& d, std::uint64_t frameIndex,
                         const std::string& detectorName)
{
    proto::Detection out;
    out.set_frame_index(frameIndex);
    out.set_detector(detectorName);
    out.set_ready(d.ready);
    out.set_obstacle(d.obstacle);
    out.set_kind(toProto(d.kind));
    out.set_confidence(d.confidence);
    for (const cv::Rect2f& r : d.regions) {
        proto::Rect* rect = out.add_regions();
        rect->set_x(r.x);
        rect->set_y(r.y);
        rect->set_width(r.width);
        rect->set_height(r.height);
    }
    out.set_has_distance(d.distanceM.has_value());
    out.set_distance_m(d.distanceM.value_or(0.0F));
    proto::PatternPose* pose = out.mutable_pose();
    pose->mutable_center()->set_x(d.pose.center.x);
    pose->mutable_center()->set_y(d.pose.center.y);
    pose->set_width(d.pose.size.width);
    pose->set_height(d.pose.size.height);
    pose->set_angle_deg(d.pose.angleDeg);
    pose->mutable_shift()->set_x(d.pose.shift.x);
    pose->mutable_shift()->set_y(d.pose.shift.y);
    fillDots(d.dots, *out.mutable_dots());
    for (const vision::StageTiming& s : d.stages) {
        proto::StageTiming* stage = out.add_stages();
        stage->set_stage(s.stage);
        stage->set_ms(s.ms);
    }
    out.set_detect_ms(d.detectMs);
    out.set_side(d.side);
    out.set_rule(d.rule);
    return out;
}

proto::ParamValue toProto(const std::string& name, const vision::ParamValue& value)
{
    proto::ParamValue out;
    out.set_name(name);
    if (const auto* d = std::get_if<double>(&value)) {
        out.set_double_value(*d);
    } else if (const auto* i = std::get_if<std::int64_t>(&value)) {
        out.set_int_value(*i);
    } else if (const auto* b = std::get_if<bool>(&value)) {
        out.set_bool_value(*b);
    } else {
        out.set_string_value(std::get<std::string>(value));
    }
    return out;
}

proto::ParamDescriptor toProto(const vision::ParamDescriptor& d)
{
    proto::ParamDescriptor out;
    out.set_name(d.name);
    out.set_group(d.group);
    out.set_label(d.label);
    switch (d.type) {
        case vision::ParamType::Double:
            out.set_type(proto::PARAM_TYPE_DOUBLE);
            break;
        case vision::ParamType::Int:
            out.set_type(proto::PARAM_TYPE_INT);
            break;
        case vision::ParamType::Bool:
            out.set_type(proto::PARAM_TYPE_BOOL);
            break;
        case vision::ParamType::Enum:
            out.set_type(proto::PARAM_TYPE_ENUM);
            break;
    }
    out.set_min(d.min);
    out.set_max(d.max);
    out.set_step(d.step);
    out.set_unit(d.unit);
    *out.mutable_default_value() = toProto(d.name, d.defaultValue);
    for (const std::string& c : d.choices) {
        out.add_choices(c);
    }
    out.set_help(d.help);
    return out;
}

std::optional<vision::ParamValue> fromProto(const proto::ParamValue& value)
{
    switch (value.value_case()) {
        case proto::ParamValue::kDoubleValue:
            return vision::ParamValue(value.double_value());
        case proto::ParamValue::kIntValue:
            return vision::ParamValue(static_cast<std::int64_t>(value.int_value()));
        case proto::ParamValue::kBoolValue:
            return vision::ParamValue(value.bool_value());
        case proto::ParamValue::kStringValue:
            return vision::ParamValue(value.string_value());
        case proto::ParamValue::VALUE_NOT_SET:
            break;
    }
    return std::nullopt;
}

Expected<vision::ParamValue> parseParamText(const vision::ParamDescriptor& d, const std::string& text)
{
    const auto bad = [&](const char* what) {
        return Status::error("detector.params." + d.name + " must be " + what + ", got '" + text + "'");
    };
    switch (d.type) {
        case vision::ParamType::Double: {
            char* end = nullptr;
            errno = 0;
            const double v = std::strtod(text.c_str(), &end);
            if (text.empty() || *end != '\0' || errno != 0) {
                return bad("a number");
            }
            return vision::validateParam(d, v);
        }
        case vision::ParamType::Int: {
            char* end = nullptr;
            errno = 0;
            const long long v = std::strtoll(text.c_str(), &end, 10);
            if (text.empty() || *end != '\0' || errno != 0) {
                return bad("an integer");
            }
            return vision::validateParam(d, static_cast<std::int64_t>(v));
        }
        case vision::ParamType::Bool:
            if (text == "true" || text == "1" || text == "yes") {
                return vision::ParamValue(true);
            }
            if (text == "false" || text == "0" || text == "no") {
                return vision::ParamValue(false);
            }
            return bad("true or false");
        case vision::ParamType::Enum:
            return vision::validateParam(d, text);
    }
    return bad("valid");
}

}  // namespace activelight::agent
