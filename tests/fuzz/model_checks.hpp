#pragma once
// What the model fuzz targets check: parseModel() never crashes, and a model it accepts is safe
// to use as the renderer uses it (predictRatio on neutral and extreme FAPs), since nothing
// re-checks a loaded model. A crash or a sanitizer report here is the finding.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "core/ftd/model.hpp"

namespace ftd::fuzz {

inline void checkLoadedModel(std::string_view bytes) {
    auto model = texture::parseModel(bytes, "fuzz.ftd");
    if (!model) return;
    const texture::FtdModel &m = *model;
    mpeg4::FapVector faps{};
    cv::Mat r = m.predictRatio(faps);
    if (r.size() != m.layout.size) std::abort();  // documented: the ratio is at crop resolution
    faps.fill(1000.0);
    r = m.predictRatio(faps);
    (void)m.neutralFps();
}

}  // namespace ftd::fuzz
