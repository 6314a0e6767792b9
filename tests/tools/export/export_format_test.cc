// rqf-export's choice of ONNX or .npz from --format and --out's extension (tools/export/export_format.h).
#include "tools/export/export_format.h"

#include <gtest/gtest.h>

namespace rqf {
namespace {

ExportFormat Chosen(std::string_view flag, const std::string& out) {
  auto format = ChooseExportFormat(flag, out);
  EXPECT_TRUE(format.ok()) << format.status().ToString();
  return format.ok() ? *format : ExportFormat::kOnnx;
}

TEST(ExportFormatTest, WithoutFormatTheExtensionDecides) {
  EXPECT_EQ(Chosen("", "p.npz"), ExportFormat::kNpz);
  EXPECT_EQ(Chosen("", "dir/P.NPZ"), ExportFormat::kNpz);
  EXPECT_EQ(Chosen("", "p.onnx"), ExportFormat::kOnnx);
}

TEST(ExportFormatTest, AnotherOrNoExtensionIsOnnxUnlessFormatSaysOtherwise) {
  EXPECT_EQ(Chosen("", "policy"), ExportFormat::kOnnx);
  EXPECT_EQ(Chosen("", "policy.bin"), ExportFormat::kOnnx);
  EXPECT_EQ(Chosen("npz", "policy.bin"), ExportFormat::kNpz);
  EXPECT_EQ(Chosen("npz", "policy"), ExportFormat::kNpz);
}

TEST(ExportFormatTest, AnOutWithoutExtensionGetsTheFormatsAndAnyOtherIsKept) {
  EXPECT_EQ(ExportPath(ExportFormat::kOnnx, "policy"), std::filesystem::path("policy.onnx"));
  EXPECT_EQ(ExportPath(ExportFormat::kNpz, "dir/policy"), std::filesystem::path("dir/policy.npz"));
  EXPECT_EQ(ExportPath(ExportFormat::kOnnx, "policy.bin"), std::filesystem::path("policy.bin"));
  EXPECT_EQ(ExportPath(ExportFormat::kNpz, "p.npz"), std::filesystem::path("p.npz"));
}

TEST(ExportFormatTest, AFormatThatAgreesWithTheExtensionIsTaken) {
  EXPECT_EQ(Chosen("npz", "p.npz"), ExportFormat::kNpz);
  EXPECT_EQ(Chosen("onnx", "p.onnx"), ExportFormat::kOnnx);
}

TEST(ExportFormatTest, AFormatThatContradictsTheExtensionIsAUsageError) {
  auto format = ChooseExportFormat("onnx", "p.npz");
  ASSERT_EQ(format.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(
      format.status().message(),
      "--format onnx contradicts --out p.npz (an .npz name): give a matching name, or leave out --format");
  EXPECT_EQ(ChooseExportFormat("npz", "p.onnx").status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ChooseExportFormat("tflite", "p").status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace rqf
