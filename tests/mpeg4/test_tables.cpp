#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "core/mpeg4/fap_table.hpp"
#include "core/mpeg4/feature_points.hpp"
#include "core/mpeg4/ibug68.hpp"

using namespace ftd;
using namespace ftd::mpeg4;

TEST(FeaturePoints, StandardGroupsHold84Points) {
    int total = 0;
    for (int g = 2; g <= 11; ++g) total += groupSize(g);
    EXPECT_EQ(total, kStandardFeaturePointCount);
    EXPECT_EQ(groupSize(1), 0);
    EXPECT_EQ(groupSize(12), 0);
    EXPECT_TRUE(isStandard({9, 15}));
    EXPECT_FALSE(isStandard({9, 16}));
    EXPECT_FALSE(isStandard({7, 2}));
}

TEST(FeaturePoints, ParseIds) {
    EXPECT_EQ(parseFeaturePointId("3.5"), (FeaturePointId{3, 5}));
    EXPECT_EQ(parseFeaturePointId("11.6"), (FeaturePointId{11, 6}));
    EXPECT_FALSE(parseFeaturePointId("3.15"));
    EXPECT_FALSE(parseFeaturePointId("3"));
    EXPECT_FALSE(parseFeaturePointId("3.5x"));
    EXPECT_FALSE(parseFeaturePointId("a.b"));
    EXPECT_FALSE(parseFeaturePointId(""));
}

TEST(FeaturePoints, ProductSetIs32DistinctStandardPoints) {
    std::set<std::string> seen;
    for (auto id : kProductFps) {
        EXPECT_TRUE(isStandard(id)) << id.toString();
        seen.insert(id.toString());
    }
    EXPECT_EQ(seen.size(), 32u);
    for (auto id : kStablePoints) EXPECT_TRUE(productIndex(id).has_value());
}

TEST(FapTable, ProductFapsEachMoveADistinctFpAxis) {
    std::set<std::pair<std::size_t, int>> used;
    for (const auto &g : kProductFapGeometry) {
        const int axis = g.axis.x != 0 ? 0 : 1;
        EXPECT_NE(norm(g.axis), 0.0) << "FAP " << g.fapId;
        EXPECT_TRUE(used.insert({g.fpIndex, axis}).second) << "FAP " << g.fapId;
    }
    EXPECT_EQ(used.size(), 31u);
}

TEST(FapTable, DirectionsInImageSpace) {
    EXPECT_EQ(imageDirection(Direction::Left), (Point{1, 0}));
    EXPECT_EQ(imageDirection(Direction::Right), (Point{-1, 0}));
    EXPECT_EQ(imageDirection(Direction::Up), (Point{0, -1}));
    EXPECT_EQ(imageDirection(Direction::Down), (Point{0, 1}));
    EXPECT_EQ(imageDirection(Direction::Forward), (Point{0, 0}));
}

#ifdef FTD_FAPS_TSV
// The compiled-in table is the one in the shared reference, row by row.
TEST(FapTable, MatchesTheSharedReferenceTsv) {
    std::ifstream in(FTD_FAPS_TSV);
    ASSERT_TRUE(in) << FTD_FAPS_TSV;
    std::string line;
    int rows = 0;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#' || line.rfind("fap\t", 0) == 0) continue;
        std::istringstream ls(line);
        int id;
        std::string name, unit, ub, dir, fp;
        ls >> id >> name >> unit >> ub >> dir >> fp;
        const FapInfo &info = fapInfo(id);
        EXPECT_EQ(info.name, name) << id;
        EXPECT_EQ(toString(info.unit), unit) << id;
        EXPECT_EQ(info.bidirectional, ub == "B") << id;
        EXPECT_EQ(toString(info.positive), dir) << id;
        EXPECT_EQ(info.fp, fp) << id;
        ++rows;
    }
    EXPECT_EQ(rows, 66);
}
#endif

TEST(Ibug68, MappingFollowsTheReadme) {
    IbugLandmarks l;
    for (std::size_t i = 0; i < kIbugCount; ++i) l[i] = {double(i), 1000.0 + double(i)};
    const FeaturePoints f = fromIbug68(l);
    EXPECT_EQ(f.at(2, 1), l[8]);
    EXPECT_EQ(f.at(3, 7), l[45]);
    EXPECT_EQ(f.at(3, 8), l[36]);
    EXPECT_EQ(f.at(9, 15), l[33]);
    EXPECT_EQ(f.at(8, 3), l[54]);
    EXPECT_DOUBLE_EQ(f.at(3, 5).x, (42 + 43 + 44 + 45 + 46 + 47) / 6.0);
    EXPECT_DOUBLE_EQ(f.at(2, 10).x, 8 + (57 - 8) / 3.0);
    EXPECT_DOUBLE_EQ(f.at(8, 8).y, 1000 + (58 + 59) / 2.0);
    EXPECT_TRUE(f.allFinite());
}
