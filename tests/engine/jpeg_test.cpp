#include "spir/engine/jpeg.h"

#include "test_support.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <turbojpeg.h>

#include <random>

namespace spir {
namespace {

std::vector<std::uint8_t> testJpeg(int width = 320, int height = 240, int quality = 50) {
  return encodeJpeg(test::testCard(width, height), quality);
}

// Offset of the first byte after the SOS segment header: the entropy-coded data.
std::size_t scanDataOffset(const std::vector<std::uint8_t>& jpeg) {
  for (std::size_t i = 2; i + 3 < jpeg.size(); ++i) {
    if (jpeg[i] == 0xFF && jpeg[i + 1] == 0xDA) return i + 2 + (jpeg[i + 2] << 8 | jpeg[i + 3]);
  }
  return 0;
}

std::size_t markerOffset(const std::vector<std::uint8_t>& jpeg, std::uint8_t marker) {
  for (std::size_t i = 2; i + 1 < jpeg.size(); ++i) {
    if (jpeg[i] == 0xFF && jpeg[i + 1] == marker) return i;
  }
  return 0;
}

double psnr(const cv::Mat& a, const cv::Mat& b) {
  return cv::PSNR(a, b);
}

TEST(Jpeg, RoundTripKeepsSizeAndContent) {
  const cv::Mat card = test::testCard(320, 240);
  const std::vector<std::uint8_t> jpeg = encodeJpeg(card, 90);
  const JpegDecodeResult result = decodeJpeg(jpeg, {});
  ASSERT_TRUE(result.ok()) << toString(result.error) << " " << result.detail;
  EXPECT_EQ(result.image.cols, 320);
  EXPECT_EQ(result.image.rows, 240);
  EXPECT_EQ(result.image.type(), CV_8UC3);
  // Same pixels as OpenCV's own decoder (both are libjpeg-turbo, islow IDCT).
  const cv::Mat reference = cv::imdecode(jpeg, cv::IMREAD_COLOR);
  EXPECT_LE(cv::norm(result.image, reference, cv::NORM_INF), 1.0);
  // Close to the source (measured 26.9 dB: the card carries sigma-8 noise).
  EXPECT_GT(psnr(result.image, card), 25.0);
  EXPECT_FALSE(result.header.grayscale);
}

TEST(Jpeg, GreyImagesDecodeToBgr) {
  cv::Mat grey;
  cv::cvtColor(test::testCard(200, 100), grey, cv::COLOR_BGR2GRAY);
  const JpegDecodeResult result = decodeJpeg(encodeJpeg(grey, 80), {});
  ASSERT_TRUE(result.ok());
  EXPECT_TRUE(result.header.grayscale);
  EXPECT_EQ(result.image.type(), CV_8UC3);
  cv::Mat channels[3];
  cv::split(result.image, channels);
  EXPECT_EQ(cv::norm(channels[0], channels[2], cv::NORM_INF), 0.0);
}

TEST(Jpeg, LowerQualityIsSmaller) {
  EXPECT_LT(testJpeg(320, 240, 15).size(), testJpeg(320, 240, 50).size());
}

TEST(Jpeg, EmptyAndNonJpegBytesAreRejected) {
  EXPECT_EQ(decodeJpeg({}, {}).error, JpegError::kEmpty);
  std::vector<std::uint8_t> png;
  cv::imencode(".png", test::testCard(64, 48), png);
  EXPECT_EQ(decodeJpeg(png, {}).error, JpegError::kNotJpeg);
  const std::vector<std::uint8_t> text{'h', 'e', 'l', 'l', 'o'};
  EXPECT_EQ(decodeJpeg(text, {}).error, JpegError::kNotJpeg);
  const std::vector<std::uint8_t> magic_only{0xFF, 0xD8, 0xFF, 0xE0, 0x00, 0x10, 0x00};
  EXPECT_EQ(decodeJpeg(magic_only, {}).error, JpegError::kBadHeader);
}

// A 55 KB-style attack: a valid stream whose SOF declares 30000 x 30000. It must
// be refused from the header, before any pixel buffer exists.
TEST(Jpeg, HugeDeclaredDimensionsAreRejectedFromTheHeader) {
  std::vector<std::uint8_t> jpeg = testJpeg(64, 64);
  const std::size_t sof = markerOffset(jpeg, 0xC0);
  ASSERT_GT(sof, 0u) << "baseline SOF0 marker not found";
  // SOF0: FF C0, length (2), precision (1), height (2), width (2).
  jpeg[sof + 5] = 30000 >> 8;
  jpeg[sof + 6] = 30000 & 0xFF;
  jpeg[sof + 7] = 30000 >> 8;
  jpeg[sof + 8] = 30000 & 0xFF;
  const JpegHeaderResult header = readJpegHeader(jpeg, {});
  EXPECT_EQ(header.error, JpegError::kDimensionsTooLarge);
  EXPECT_EQ(header.header.width, 30000);
  EXPECT_EQ(header.header.height, 30000);
  const JpegDecodeResult decoded = decodeJpeg(jpeg, {});
  EXPECT_EQ(decoded.error, JpegError::kDimensionsTooLarge);
  EXPECT_TRUE(decoded.image.empty());
  EXPECT_NE(decoded.detail.find("30000x30000"), std::string::npos) << decoded.detail;
  // The limit is the caller's: a tighter one refuses a normal image too.
  EXPECT_EQ(decodeJpeg(testJpeg(640, 480), {320, 240}).error, JpegError::kDimensionsTooLarge);
  EXPECT_TRUE(decodeJpeg(testJpeg(640, 480), {640, 480}).ok());
}

// A CMYK source makes TurboJPEG write a YCCK JPEG (Adobe marker, 4 components).
std::vector<std::uint8_t> cmykJpeg(int width, int height) {
  std::vector<std::uint8_t> pixels(static_cast<std::size_t>(width) * height * 4);
  for (std::size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<std::uint8_t>(i * 7);
  tjhandle handle = tjInitCompress();
  unsigned char* buffer = nullptr;
  unsigned long size = 0;
  const int rc = tjCompress2(handle, pixels.data(), width, width * 4, height, TJPF_CMYK, &buffer,
                             &size, TJSAMP_444, 80, 0);
  tjDestroy(handle);
  std::vector<std::uint8_t> bytes;
  if (rc == 0) bytes.assign(buffer, buffer + size);
  tjFree(buffer);
  return bytes;
}

// A CMYK JPEG was called "corrupt or truncated".
TEST(Jpeg, CmykIsRefusedAsAnUnsupportedColourSpace) {
  const std::vector<std::uint8_t> jpeg = cmykJpeg(64, 48);
  ASSERT_FALSE(jpeg.empty()) << "TurboJPEG could not write a CMYK JPEG";
  const JpegHeaderResult header = readJpegHeader(jpeg, {});
  EXPECT_EQ(header.error, JpegError::kUnsupportedColourSpace);
  EXPECT_TRUE(header.header.cmyk);
  EXPECT_EQ(header.header.width, 64);
  const JpegDecodeResult decoded = decodeJpeg(jpeg, {});
  EXPECT_EQ(decoded.error, JpegError::kUnsupportedColourSpace);
  EXPECT_TRUE(decoded.image.empty());
  EXPECT_STREQ(toString(decoded.error), "unsupported JPEG colour space (CMYK or YCCK)");
  // It costs that image only.
  EXPECT_TRUE(decodeJpeg(testJpeg(), {}).ok());
}

TEST(Jpeg, TruncatedStreamsAreRejectedNotGreyFilled) {
  const std::vector<std::uint8_t> jpeg = testJpeg();
  const std::size_t scan = scanDataOffset(jpeg);
  ASSERT_GT(scan, 0u);
  int rejected = 0;
  int tried = 0;
  // Cut inside the headers, inside the scan and just before EOI.
  for (std::size_t keep : {std::size_t{3}, std::size_t{20}, scan - 5, scan + 10, jpeg.size() / 2,
                           jpeg.size() - 10, jpeg.size() - 2}) {
    std::vector<std::uint8_t> cut(jpeg.begin(), jpeg.begin() + keep);
    const JpegDecodeResult r = decodeJpeg(cut, {});
    ++tried;
    if (!r.ok()) ++rejected;
    EXPECT_FALSE(r.ok()) << "kept " << keep << " of " << jpeg.size() << " bytes";
    EXPECT_TRUE(r.image.empty());
  }
  EXPECT_EQ(rejected, tried);
}

// (A flipped DHT *marker* is not among them: it turns the table into an APP0
// segment, and libjpeg-turbo then decodes with its standard tables, which are
// the ones TurboJPEG encoded with. This test used to list it and passed only
// because the first rejection had left the thread's decompressor failed.)
TEST(Jpeg, FlippedStructureBytesAreRejected) {
  const std::vector<std::uint8_t> jpeg = testJpeg();
  struct Case {
    std::size_t offset;
    const char* what;
  };
  const std::size_t sof = markerOffset(jpeg, 0xC0);
  const std::size_t sos = markerOffset(jpeg, 0xDA);
  const std::size_t dht = markerOffset(jpeg, 0xC4);
  for (const Case& c : {Case{0, "SOI"}, Case{1, "SOI"}, Case{sof + 1, "SOF marker"},
                        Case{sof + 9, "SOF component count"}, Case{sos + 1, "SOS marker"},
                        Case{sos + 4, "SOS component count"}, Case{dht + 3, "DHT length"}}) {
    std::vector<std::uint8_t> flipped = jpeg;
    flipped[c.offset] ^= 0x24;
    EXPECT_FALSE(decodeJpeg(flipped, {}).ok()) << c.what << " at " << c.offset;
  }
}

// JPEG carries no checksum, so a flip in the entropy-coded data that still
// forms valid Huffman codes decodes to a wrong block; libjpeg cannot see it.
// What must hold: every flip is either rejected or decodes to the declared
// size (never a crash, never a different size), and the flips that break the
// code stream are rejected. Measured with libjpeg-turbo 2.1.5 on this input:
// 51 of these 300 flips are caught; the bound below guards against a decoder
// that accepts everything (integrity over the link is the transport's job).
TEST(Jpeg, BitFlipsInScanDataAreCaughtOrHarmless) {
  const std::vector<std::uint8_t> jpeg = testJpeg(320, 240, 50);
  const std::size_t scan = scanDataOffset(jpeg);
  std::mt19937 rng(2026);
  std::uniform_int_distribution<std::size_t> where(scan, jpeg.size() - 3);
  std::uniform_int_distribution<int> bit(0, 7);
  int rejected = 0;
  const int trials = 300;
  for (int i = 0; i < trials; ++i) {
    std::vector<std::uint8_t> flipped = jpeg;
    flipped[where(rng)] ^= static_cast<std::uint8_t>(1 << bit(rng));
    const JpegDecodeResult r = decodeJpeg(flipped, {});
    if (!r.ok()) {
      ++rejected;
      EXPECT_TRUE(r.image.empty());
    } else {
      EXPECT_EQ(r.image.cols, 320);
      EXPECT_EQ(r.image.rows, 240);
    }
  }
  RecordProperty("rejected_of_300", rejected);
  EXPECT_GE(rejected, 30) << "only " << rejected << " of " << trials << " caught";
}

// One JPEG whose header TurboJPEG cannot read used to
// leave the thread's decompressor failed, so every later valid image on that
// thread was refused too. Each hostile packet must cost itself only.
TEST(Jpeg, ABadHeaderCostsOnlyItself) {
  const std::vector<std::uint8_t> good = testJpeg();
  std::vector<std::vector<std::uint8_t>> hostile;
  {
    std::mt19937 rng(5);
    std::vector<std::uint8_t> random = {0xFF, 0xD8, 0xFF};
    for (int i = 0; i < 600; ++i) random.push_back(static_cast<std::uint8_t>(rng()));
    hostile.push_back(random);
  }
  const std::size_t sof = markerOffset(good, 0xC0);
  ASSERT_GT(sof, 0u);
  std::vector<std::uint8_t> huge = good;  // 65535 x 65535
  huge[sof + 5] = huge[sof + 6] = huge[sof + 7] = huge[sof + 8] = 0xFF;
  hostile.push_back(huge);
  std::vector<std::uint8_t> flat = good;  // zero height
  flat[sof + 5] = flat[sof + 6] = 0;
  hostile.push_back(flat);
  const std::size_t dht = markerOffset(good, 0xC4);
  ASSERT_GT(dht, 0u);
  std::vector<std::uint8_t> dht_length = good;  // a DHT segment 1 byte long
  dht_length[dht + 2] = 0;
  dht_length[dht + 3] = 1;
  hostile.push_back(dht_length);
  for (std::size_t i = 0; i < hostile.size(); ++i) {
    EXPECT_FALSE(decodeJpeg(hostile[i], {}).ok()) << "hostile input " << i;
    const JpegDecodeResult after = decodeJpeg(good, {});
    EXPECT_TRUE(after.ok()) << "after hostile input " << i << ": " << toString(after.error) << " "
                            << after.detail;
    EXPECT_TRUE(readJpegHeader(good, {}).ok()) << "after hostile input " << i;
  }
}

TEST(Jpeg, EncoderRejectsBadInput) {
  EXPECT_THROW(encodeJpeg(cv::Mat(), 50), std::invalid_argument);
  EXPECT_THROW(encodeJpeg(cv::Mat(10, 10, CV_32FC3), 50), std::invalid_argument);
  EXPECT_THROW(encodeJpeg(test::testCard(16, 16), 0), std::invalid_argument);
  EXPECT_THROW(encodeJpeg(test::testCard(16, 16), 101), std::invalid_argument);
}

// Real data: a KITTI frame (rectified grey, 1226 x 370) through the paper's
// SPIR quality setting and back.
TEST(Jpeg, RealKittiFrameRoundTrip) {
  SPIR_REQUIRE_SHARED_DATA("kitti06/image_l/000000.png");
  const cv::Mat frame = cv::imread((test::sharedData() / "kitti06/image_l/000000.png").string(),
                                   cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(frame.empty());
  const std::vector<std::uint8_t> jpeg = encodeJpeg(frame, 50);
  const JpegDecodeResult r = decodeJpeg(jpeg, {});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.image.cols, 1226);
  EXPECT_EQ(r.image.rows, 370);
  cv::Mat grey;
  cv::cvtColor(r.image, grey, cv::COLOR_BGR2GRAY);
  EXPECT_GT(psnr(grey, frame), 30.0);
}

}  // namespace
}  // namespace spir
