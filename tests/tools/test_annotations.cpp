#include <gtest/gtest.h>

#include <fstream>

#include "tests/support/synthetic_face.hpp"
#include "tools/common/performer_clip.hpp"

using namespace ftd;

namespace {
std::string write(const std::string &name, const std::string &text) {
    const std::string path = ::testing::TempDir() + name;
    std::ofstream(path) << text;
    return path;
}
std::string csvHeader() {
    std::string h = "frame";
    for (auto id : mpeg4::kProductFps) h += "," + id.toString() + ".x," + id.toString() + ".y";
    return h;
}
std::string csvRow(int frame, const mpeg4::FeaturePoints &f) {
    std::string r = std::to_string(frame);
    for (std::size_t i = 0; i < mpeg4::kFpCount; ++i) r += "," + std::to_string(f[i].x) + "," + std::to_string(f[i].y);
    return r;
}
}  // namespace

TEST(Annotations, CsvAndJsonGiveTheSamePoints) {
    const auto face = test::syntheticNeutralFace();
    const auto csv = write("a.csv", "# hand-marked\n" + csvHeader() + "\n" + csvRow(0, face) + "\n" + csvRow(7, face) + "\n");
    auto a = tools::readAnnotations(csv);
    ASSERT_TRUE(a.ok()) << a.error().message;
    ASSERT_EQ(a->size(), 2u);
    EXPECT_EQ((*a)[1].first, 7);
    for (std::size_t i = 0; i < mpeg4::kFpCount; ++i) EXPECT_NEAR((*a)[1].second[i].x, face[i].x, 1e-6);

    std::string json = R"({"frames":[{"frame":3,"points":{)";
    for (std::size_t i = 0; i < mpeg4::kFpCount; ++i) {
        json += (i ? "," : "") + std::string("\"") + mpeg4::kProductFps[i].toString() + "\":[" +
                std::to_string(face[i].x) + "," + std::to_string(face[i].y) + "]";
    }
    json += "}}]}";
    auto j = tools::readAnnotations(write("a.json", json));
    ASSERT_TRUE(j.ok()) << j.error().message;
    EXPECT_EQ((*j)[0].first, 3);
    EXPECT_NEAR((*j)[0].second.at(9, 15).y, face.at(9, 15).y, 1e-6);
}

TEST(Annotations, BadFilesNameTheLineOrKey) {
    auto e = [](const std::string &name, const std::string &text) {
        auto r = tools::readAnnotations(write(name, text));
        EXPECT_FALSE(r.ok());
        return r.ok() ? std::string() : r.error().message;
    };
    EXPECT_NE(e("b1.csv", "frame,9.99.x\n").find("b1.csv:1: column '9.99.x'"), std::string::npos);
    EXPECT_NE(e("b2.csv", csvHeader() + "\n0,1,2\n").find("b2.csv:2: expected 65 values, found 3"), std::string::npos);
    std::string row = csvRow(0, test::syntheticNeutralFace());
    row.replace(row.find(',') + 1, 3, "abc");
    EXPECT_NE(e("b3.csv", csvHeader() + "\n" + row + "\n").find("b3.csv:2: a value is not a number"), std::string::npos);
    EXPECT_NE(e("b4.json", R"({"frames":[{"frame":0,"points":{}}]})").find("frames[0].points lacks 2.1"), std::string::npos);
    EXPECT_NE(e("b5.json", "{ not json").find("b5.json"), std::string::npos);
    auto missing = tools::readAnnotations("/nonexistent/x.csv");
    ASSERT_FALSE(missing.ok());
    EXPECT_EQ(missing.error().code, ErrorCode::NotFound);
}
