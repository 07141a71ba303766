#include "tools/common/train_options.hpp"

#include <stdexcept>

namespace ftd::tools {

void declareLearningOptions(cli::Parser &a) {
    a.option("annotations", "FILE", "per-frame FPs (CSV or JSON) instead of dlib landmarks");
    a.option("landmarks", "PATH", "dlib's 68-point shape predictor",
             "/usr/share/dlib/shape_predictor_68_face_landmarks.dat");
    a.option("neutral-frame", "N", "the neutral frame (default: frame 0, or a better one when 0 is not neutral)");
    a.option("stride", "N", "use every N-th frame", "1");
    a.option("max-frames", "N", "at most N key-frames", "1200");
    a.option("select", "time|fap", "spread key-frames over the clip or over FAP space", "time");
    a.option("detect-scale", "S", "run the face detector at this scale of the frame", "1");
    a.option("variance", "V", "keep eigenERIs up to this share of variance", "0.97");
    a.option("components", "K", "keep exactly K eigenERIs (overrides --variance)");
    a.option("max-components", "K", "never keep more than K eigenERIs", "120");
    a.option("svr", "KIND", "nu-rbf, eps-rbf, nu-linear, eps-linear or ridge", "nu-rbf");
    a.option("search-seconds", "S", "time bound of the hyper-parameter grid search", "30");
    a.option("input-scale", "common|per-fap", "divide FAPs by one common spread or each by its own", "common");
    a.option("crop", "WxH", "the model crop", "200x240");
    a.option("ratio", "colour|luma", "a ratio per colour channel, or of luminance", "colour");
    a.option("eri-scale", "S", "ratio-image resolution as a share of the crop", "0.5");
    a.option("regions", "global|local", "one eigenERI space and SVR bank for the face, or one per region\n"
             "(forehead, eyes, cheeks, mouth), each driven by its own FAPs", "global");
    a.option("region-components", "K", "with --regions local: at most K eigenERIs per region", "40");
    a.option("region-faps", "own|all", "with --regions local: each region's SVRs see its own FAP groups, or all 31\n"
             "(a diagnostic)", "own");
}

ClipOptions clipOptions(const cli::Parser &a) {
    ClipOptions o;
    o.annotations = a.has("annotations") ? a.get("annotations") : "";
    if (a.has("neutral-frame")) o.neutralFrame = static_cast<int>(a.getInt("neutral-frame", 0, 10'000'000));
    o.stride = static_cast<int>(a.getInt("stride", 1, 1000));
    o.maxFrames = static_cast<int>(a.getInt("max-frames", 20, 100'000));
    o.select = a.get("select");
    if (o.select != "time" && o.select != "fap") {
        throw std::runtime_error("--select: expected 'time' or 'fap', got '" + o.select + "'");
    }
    o.detectScale = a.getDouble("detect-scale", 0.1, 4);
    return o;
}

texture::TrainerOptions trainerOptions(const cli::Parser &a) {
    texture::TrainerOptions o;
    o.pca.varianceTarget = a.getDouble("variance", 0.1, 1.0);
    if (a.has("components")) o.pca.fixedComponents = static_cast<int>(a.getInt("components", 1, 10000));
    o.pca.maxComponents = static_cast<int>(a.getInt("max-components", 1, 10000));
    auto kind = texture::parseRegressorKind(a.get("svr"));
    if (!kind) throw std::runtime_error("--svr: " + kind.error().message);
    o.regressor.kind = *kind;
    o.regressor.searchSeconds = a.getDouble("search-seconds", 0, 3600);
    const std::string scale = a.get("input-scale");
    if (scale != "common" && scale != "per-fap") {
        throw std::runtime_error("--input-scale: expected 'common' or 'per-fap', got '" + scale + "'");
    }
    o.regressor.commonInputScale = scale == "common";
    const std::string crop = a.get("crop");
    int w = 0, h = 0;
    char x = 0, extra = 0;
    if (std::sscanf(crop.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || x != 'x' || w < 32 ||
        h < 32 || w > 1024 || h > 1024) {
        throw std::runtime_error("--crop: expected WxH between 32x32 and 1024x1024, got '" + crop + "'");
    }
    o.layout.size = cv::Size(w, h);
    const std::string ratio = a.get("ratio");
    if (ratio != "colour" && ratio != "color" && ratio != "luma") {
        throw std::runtime_error("--ratio: expected 'colour' or 'luma', got '" + ratio + "'");
    }
    o.eri.colour = ratio != "luma";
    o.eri.scale = a.getDouble("eri-scale", 0.1, 1.0);
    o.featherSigma = 3.0 * w / 200.0;
    auto regions = texture::parseRegionLayout(a.get("regions"));
    if (!regions) throw std::runtime_error("--regions: " + regions.error().message);
    o.regions = *regions;
    o.regionMaxComponents = static_cast<int>(a.getInt("region-components", 1, 10000));
    const std::string regionFaps = a.get("region-faps");
    if (regionFaps != "own" && regionFaps != "all") {
        throw std::runtime_error("--region-faps: expected 'own' or 'all', got '" + regionFaps + "'");
    }
    o.regionAllFaps = regionFaps == "all";
    return o;
}

}  // namespace ftd::tools
