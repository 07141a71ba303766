#include "core/mpeg4/ibug68.hpp"

#include <initializer_list>

namespace ftd::mpeg4 {

namespace {
Point mean(const IbugLandmarks &l, std::initializer_list<int> idx) {
    Point s;
    for (int i : idx) s += l[static_cast<std::size_t>(i)];
    return s / static_cast<double>(idx.size());
}
}  // namespace

FeaturePoints fromIbug68(const IbugLandmarks &l) {
    auto at = [&](int i) { return l[static_cast<std::size_t>(i)]; };
    FeaturePoints f;
    f.at(2, 1) = at(8);
    f.at(2, 2) = at(62);
    f.at(2, 3) = at(66);
    f.at(2, 10) = at(8) + (at(57) - at(8)) / 3.0;
    f.at(3, 1) = mean(l, {43, 44});
    f.at(3, 2) = mean(l, {37, 38});
    f.at(3, 3) = mean(l, {46, 47});
    f.at(3, 4) = mean(l, {40, 41});
    f.at(3, 5) = mean(l, {42, 43, 44, 45, 46, 47});
    f.at(3, 6) = mean(l, {36, 37, 38, 39, 40, 41});
    f.at(3, 7) = at(45);
    f.at(3, 8) = at(36);
    f.at(3, 11) = at(42);
    f.at(3, 12) = at(39);
    f.at(4, 1) = at(22);
    f.at(4, 2) = at(21);
    f.at(4, 3) = at(24);
    f.at(4, 4) = at(19);
    f.at(4, 5) = at(26);
    f.at(4, 6) = at(17);
    f.at(8, 1) = at(51);
    f.at(8, 2) = at(57);
    f.at(8, 3) = at(54);
    f.at(8, 4) = at(48);
    f.at(8, 5) = mean(l, {52, 53});
    f.at(8, 6) = mean(l, {49, 50});
    f.at(8, 7) = mean(l, {55, 56});
    f.at(8, 8) = mean(l, {58, 59});
    f.at(9, 1) = at(35);
    f.at(9, 2) = at(31);
    f.at(9, 3) = at(30);
    f.at(9, 15) = at(33);
    return f;
}

}  // namespace ftd::mpeg4
