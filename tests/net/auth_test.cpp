// HMAC-SHA256 known answers (RFC 4231), nonces and constant-time comparison.
#include "activelight/net/auth.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace activelight::net {
namespace {

std::string fromHex(const std::string& hex)
{
    std::string bytes;
    for (std::size_t i = 0; i + 1 < hex.size(); i += 2) {
        bytes.push_back(static_cast<char>(std::stoi(hex.substr(i, 2), nullptr, 16)));
    }
    return bytes;
}

TEST(Auth, HmacSha256MatchesRfc4231TestCase1)
{
    const std::string key(20, '\x0b');
    EXPECT_EQ(toHex(hmacSha256(key, "Hi There")),
              "b0344c61d8db38535ca8afceaf0bf12b881dc200c9833da726e9376c2e32cff7");
}

TEST(Auth, HmacSha256MatchesRfc4231TestCase2)
{
    EXPECT_EQ(toHex(hmacSha256("Jefe", "what do ya want for nothing?")),
              "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843");
}

TEST(Auth, HmacSha256MatchesRfc4231TestCase6WithLongKey)
{
    const std::string key(131, '\xaa');
    EXPECT_EQ(toHex(hmacSha256(key, "Test Using Larger Than Block-Size Key - Hash Key First")),
              "60e431591ee0b67f0d8a26aacbf5b77f8e0bc6213728c5140546040f0ee37f54");
}

TEST(Auth, HmacSha256AcceptsEmptyKeyAndMessage)
{
    // Widely published value of HMAC-SHA256("", "").
    EXPECT_EQ(toHex(hmacSha256("", "")),
              "b613679a0814d9ec772f95d778c35fc5ff1697c493715653c6c712144292c5ad");
}

TEST(Auth, NoncesHaveTheRightSizeAndDiffer)
{
    std::set<std::string> seen;
    for (int i = 0; i < 16; ++i) {
        const std::string nonce = makeNonce();
        EXPECT_EQ(nonce.size(), kNonceBytes);
        seen.insert(nonce);
    }
    EXPECT_EQ(seen.size(), 16U);
}

TEST(Auth, ConstantTimeEqualsComparesContentAndSize)
{
    EXPECT_TRUE(constantTimeEquals("abc", "abc"));
    EXPECT_TRUE(constantTimeEquals("", ""));
    EXPECT_FALSE(constantTimeEquals("abc", "abd"));
    EXPECT_FALSE(constantTimeEquals("abc", "abcd"));
    EXPECT_FALSE(constantTimeEquals(std::string("a\0b", 3), std::string("a\0c", 3)));
}

TEST(Auth, VerifyAcceptsOnlyTheRightKeyAndNonce)
{
    const std::string nonce = makeNonce();
    const std::string response = hmacSha256("operator key", nonce);
    EXPECT_EQ(response.size(), kHmacSha256Bytes);
    EXPECT_TRUE(verifyHmacResponse("operator key", nonce, response));
    EXPECT_FALSE(verifyHmacResponse("other key", nonce, response));
    EXPECT_FALSE(verifyHmacResponse("operator key", makeNonce(), response));
    EXPECT_FALSE(verifyHmacResponse("operator key", nonce, response.substr(0, 31)));
}

TEST(Auth, ToHexRoundTrips)
{
    const std::string bytes("\x00\x01\xAB\xFF", 4);
    EXPECT_EQ(toHex(bytes), "0001abff");
    EXPECT_EQ(fromHex(toHex(bytes)), bytes);
}

}  // namespace
}  // namespace activelight::net
