// Validation of user-supplied text (names, labels, descriptions) before it is
// shown, logged or written into JSON and YAML files, which require UTF-8.
#pragma once

#include <cstdint>
#include <string_view>

namespace activelight {

// Which characters besides well-formed UTF-8 a text may or may not contain.
struct TextPolicy {
    // C0 controls (U+0000-U+001F), DEL (U+007F) and C1 controls (U+0080-U+009F).
    bool allowControls = false;
    // Line feed and tab, even when other controls are refused.
    bool allowLineBreaks = false;
};

// True when `text` is well-formed UTF-8 (RFC 3629: no overlong forms, no
// surrogates, nothing above U+10FFFF, no truncated sequence) and holds only
// the characters `policy` allows.
inline bool isUtf8Text(std::string_view text, TextPolicy policy = {})
{
    const auto controlAllowed = [&](std::uint32_t cp) {
        if (policy.allowControls) {
            return true;
        }
        return policy.allowLineBreaks && (cp == '\n' || cp == '\t');
    };
    std::size_t i = 0;
    while (i < text.size()) {
        const auto c = static_cast<unsigned char>(text[i]);
        if (c < 0x80) {
            if ((c < 0x20 || c == 0x7F) && !controlAllowed(c)) {
                return false;
            }
            ++i;
            continue;
        }
        // Lead byte: the sequence's length and the first bits of the code point.
        std::size_t extra = 0;
        std::uint32_t cp = 0;
        if (c >= 0xC2 && c <= 0xDF) {
            extra = 1;
            cp = c & 0x1FU;
        } else if (c >= 0xE0 && c <= 0xEF) {
            extra = 2;
            cp = c & 0x0FU;
        } else if (c >= 0xF0 && c <= 0xF4) {
            extra = 3;
            cp = c & 0x07U;
        } else {
            return false;  // continuation byte, overlong 2-byte lead, or beyond U+10FFFF
        }
        if (extra >= text.size() - i) {
            return false;  // truncated sequence
        }
        for (std::size_t k = 1; k <= extra; ++k) {
            const auto cc = static_cast<unsigned char>(text[i + k]);
            if ((cc & 0xC0U) != 0x80U) {
                return false;
            }
            cp = (cp << 6U) | (cc & 0x3FU);
        }
        const bool overlong = (extra == 2 && cp < 0x800) || (extra == 3 && cp < 0x10000);
        if (overlong || (cp >= 0xD800 && cp <= 0xDFFF) || cp > 0x10FFFF) {
            return false;
        }
        if (cp < 0xA0 && !controlAllowed(cp)) {
            return false;  // a C1 control
        }
        i += extra + 1;
    }
    return true;
}

}  // namespace activelight
