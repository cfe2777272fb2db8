// isUtf8Text: well-formed UTF-8 per RFC 3629 and the control-character policies.
#include "activelight/base/utf8.h"

#include <gtest/gtest.h>

#include <string>

namespace activelight {
namespace {

using namespace std::string_literals;

TEST(Utf8Text, AcceptsAsciiAndMultiByteCharacters)
{
    EXPECT_TRUE(isUtf8Text(""));
    EXPECT_TRUE(isUtf8Text("mud_rock 5 km/h"));
    EXPECT_TRUE(isUtf8Text("Ger\xC3\xB6ll"));                 // U+00F6
    EXPECT_TRUE(isUtf8Text("\xE2\x82\xAC 20\xC3\x97" "20"));  // U+20AC, U+00D7
    EXPECT_TRUE(isUtf8Text("\xF0\x9F\x9A\x80"));              // U+1F680
    EXPECT_TRUE(isUtf8Text("\xF4\x8F\xBF\xBF"));              // U+10FFFF, the last code point
    EXPECT_TRUE(isUtf8Text("\xC2\xA0"));                      // U+00A0, first after the C1 block
}

TEST(Utf8Text, RejectsMalformedSequences)
{
    EXPECT_FALSE(isUtf8Text("\x80"));              // lone continuation byte
    EXPECT_FALSE(isUtf8Text("\xC3"));              // truncated 2-byte sequence
    EXPECT_FALSE(isUtf8Text("ab\xE2\x82"));        // truncated 3-byte sequence at the end
    EXPECT_FALSE(isUtf8Text("\xC3(x"));            // bad continuation
    EXPECT_FALSE(isUtf8Text("\xC0\xAF"));          // overlong '/'
    EXPECT_FALSE(isUtf8Text("\xE0\x80\xAF"));      // overlong, 3 bytes
    EXPECT_FALSE(isUtf8Text("\xF0\x80\x80\xAF"));  // overlong, 4 bytes
    EXPECT_FALSE(isUtf8Text("\xED\xA0\x80"));      // surrogate U+D800
    EXPECT_FALSE(isUtf8Text("\xF4\x90\x80\x80"));  // U+110000
    EXPECT_FALSE(isUtf8Text("\xF5\x80\x80\x80"));  // lead byte beyond Unicode
    EXPECT_FALSE(isUtf8Text("\xFF"));
}

TEST(Utf8Text, ControlCharactersFollowThePolicy)
{
    const TextPolicy lines{.allowControls = false, .allowLineBreaks = true};
    const TextPolicy any{.allowControls = true, .allowLineBreaks = false};

    EXPECT_FALSE(isUtf8Text("a\nb"));
    EXPECT_TRUE(isUtf8Text("a\nb\tc", lines));
    EXPECT_FALSE(isUtf8Text("a\rb", lines));
    EXPECT_FALSE(isUtf8Text("a\x7F", lines));
    EXPECT_FALSE(isUtf8Text("a\0b"s));
    EXPECT_FALSE(isUtf8Text("\xC2\x85"));  // U+0085, a C1 control
    EXPECT_FALSE(isUtf8Text("\xC2\x85", lines));

    EXPECT_TRUE(isUtf8Text("a\rb\x1B[0m\x7F", any));
    EXPECT_TRUE(isUtf8Text("\xC2\x85", any));
    EXPECT_TRUE(isUtf8Text("a\0b"s, any));
    EXPECT_FALSE(isUtf8Text("\xED\xA0\x80", any));  // control freedom does not excuse bad UTF-8
}

}  // namespace
}  // namespace activelight
