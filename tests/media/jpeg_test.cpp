// JPEG helpers: encode/decode, header size, completeness.
#include "media_test_util.h"

#include <gtest/gtest.h>

namespace activelight::media {
namespace {

TEST(Jpeg, EncodeDecodeRoundTrip)
{
    const cv::Mat frame = testing::syntheticFrame(7);
    auto jpeg = encodeJpeg(frame, 90);
    ASSERT_TRUE(jpeg.hasValue()) << jpeg.error();
    auto image = decodeJpeg(*jpeg);
    ASSERT_TRUE(image.hasValue()) << image.error();
    EXPECT_EQ(image->size(), frame.size());
    EXPECT_EQ(image->type(), CV_8UC3);
    EXPECT_EQ(testing::frameIndexFromImage(*image), 7);
}

TEST(Jpeg, QualityChangesSize)
{
    cv::Mat noise(240, 320, CV_8UC3);
    cv::randu(noise, 0, 255);
    auto low = encodeJpeg(noise, 10);
    auto high = encodeJpeg(noise, 95);
    ASSERT_TRUE(low.hasValue() && high.hasValue());
    EXPECT_LT(low->size(), high->size());
    EXPECT_FALSE(encodeJpeg(noise, 0).hasValue());
    EXPECT_FALSE(encodeJpeg(noise, 101).hasValue());
    EXPECT_FALSE(encodeJpeg(cv::Mat(), 50).hasValue());
}

TEST(Jpeg, SizeFromHeader)
{
    auto jpeg = encodeJpeg(testing::syntheticFrame(0, 640, 480), 70);
    ASSERT_TRUE(jpeg.hasValue());
    auto size = jpegSize(*jpeg);
    ASSERT_TRUE(size.hasValue()) << size.error();
    EXPECT_EQ(*size, cv::Size(640, 480));
    EXPECT_FALSE(jpegSize("not a jpeg").hasValue());
    EXPECT_FALSE(jpegSize(std::string("\xFF\xD8\xFF", 3)).hasValue());
}

TEST(Jpeg, CompletenessDetectsCutOffData)
{
    auto jpeg = encodeJpeg(testing::syntheticFrame(3), 70);
    ASSERT_TRUE(jpeg.hasValue());
    EXPECT_TRUE(jpegComplete(*jpeg));
    EXPECT_TRUE(jpegComplete(*jpeg + std::string(4, '\0')));
    EXPECT_FALSE(jpegComplete(jpeg->substr(0, jpeg->size() / 2)));
    EXPECT_FALSE(jpegComplete(jpeg->substr(0, jpeg->size() - 1)));
    EXPECT_FALSE(jpegComplete(""));
}

TEST(Jpeg, DecodeRejectsGarbage)
{
    EXPECT_FALSE(decodeJpeg("").hasValue());
    EXPECT_FALSE(decodeJpeg("GIF89a....").hasValue());
    EXPECT_FALSE(decodeJpeg(std::string("\xFF\xD8\xFF\xE0garbage", 11)).hasValue());
}

}  // namespace
}  // namespace activelight::media
