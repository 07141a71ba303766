#include "tools/synth/command_line.hpp"

#include <cstdio>
#include <stdexcept>

#include "core/mpeg4/head_pose_3d.hpp"
#include "tools/synth/frame_sink.hpp"

namespace ftd::tools {

namespace {

Error usage(const std::string &message) {
    return makeError(ErrorCode::InvalidArgument, message);
}

// "LO,HI" as two numbers, nothing else around them.
bool parsePair(const std::string &text, double &lo, double &hi) {
    char comma = 0, extra = 0;
    return std::sscanf(text.c_str(), "%lf%c%lf%c", &lo, &comma, &hi, &extra) == 3 && comma == ',';
}

}  // namespace

cli::Parser synthParser() {
    cli::Parser args(
        "ftd-synth", "--model M --target IMG (--faps F.fap | --drive VIDEO) --out OUT [options]",
        "Drives a neutral portrait with FAPs through an FTD model (the paper's synthesis): the "
        "FAPs\n"
        "predict an expression ratio image, which is applied to the portrait warped to the "
        "model's\n"
        "neutral shape, and the result is warped once to the portrait's new FPs and composited "
        "into\n"
        "it. FAPs come from a .fap file or from a performer video tracked frame by frame (dlib).\n"
        "OUT is a video (.mp4, .avi; at the input's frame rate) or a folder of PNGs. --sheet "
        "writes\n"
        "the paper's Fig. 6 as a grid: the neutral and the most expressive frames; columns the\n"
        "performer (with --drive), the performer's own texture re-synthesised, the target.\n\n"
        "exit status: 0 frames written, 1 synthesis failed (message says why), 2 bad command "
        "line.");
    args.option("model", "MODEL", "the FTD model (ftd-train)");
    args.option("target", "IMAGE",
                "the portrait to drive (a neutral, frontal face; under 40 px between the pupils it is\n"
                "enlarged, and its chin or a cheek may run off the edge by half an eye distance: both\n"
                "with a warning)");
    args.option(
        "target-points", "FILE",
        "the target's 32 FPs (CSV or JSON as ftd-train --annotations; first row) instead of dlib");
    args.option(
        "face", "N",
        "which face when the portrait has several, numbered from 0 = the largest (default: 0)");
    args.option("detect-scale", "S",
                "run the face detector at this scale only (default: 1, then 0.5, then 2)");
    args.option("faps", "FILE", "drive with a .fap file");
    args.option("drive", "VIDEO", "drive with a performer video (FPs by dlib on every frame)");
    args.option("pose", "3d|3d-rigid|2d",
                "with --drive: how the performer's head pose is taken out of the FAPs: the "
                "tracker's 3D mean\n"
                "face with the landmarks' turn slide (as the live tracker), the 3D mean face "
                "alone, or the\n"
                "2D similarity to the neutral (roll only)",
                "3d");
    args.option(
        "fov", "DEG",
        "with --drive and a 3D --pose: the performer camera's horizontal field of view, for the\n"
        "perspective correction of a turning head (0: none)",
        cli::formatDefault(mpeg4::kDefaultHorizontalFovDegrees));
    args.option(
        "neutral-frame", "N",
        "the performer's neutral frame (default: frame 0, or a better one when 0 is not neutral)");
    args.option("first-frames", "N", "use only the first N frames of the input");
    args.option("stride", "N", "use every N-th frame of the driving video", "1");
    args.option("out", "OUT", "a video file (.mp4, .avi) or a folder for PNG frames");
    args.option("sheet", "PNG", "write the Fig. 6 contact sheet here");
    args.option(
        "report", "DIR",
        "with --drive: the follow report (follow.json, follow.png, follow_sheet.png) and, for\n"
        "the ftd method, the texture report (texture.json, texture.png: FTD vs geometry-only per\n"
        "region, expressive vs calm frames); the follow report has dlib run afresh on\n"
        "every performer and avatar frame, r and gain per feature (eyes, brows, mouth, jaw, roll)");
    args.option("sheet-rows", "N", "rows of the sheet (the neutral and N-1 expressive frames)",
                "7");
    args.flag("compare", "add geometry-only and (with --drive) Liu columns to the sheet");
    args.option("method", "ftd|geometry|liu",
                "FTD, geometry-only warping, or Liu et al.'s ratio mapping (needs --drive)", "ftd");
    args.option("ratio", "luma|colour|raw",
                "how the ratio is applied: one luminance ratio, a gain-normalised ratio per "
                "channel, or untouched",
                "luma");
    args.option("ratio-blur", "PX", "Gaussian smoothing of the ratio, px at model-crop resolution",
                "2");
    args.option("ratio-limits", "LO,HI", "limits of the applied ratio", "0.5,2");
    args.flag("no-gain", "do not normalise the ratio's global gain");
    args.option("ratio-broad", "F",
                "take out of the ratio what varies over more than F eye distances (the\n"
                "performer's lighting; 0 keeps it)",
                "0.12");
    args.option("texture-gain", "G", "the texture's strength: the ratio's deviation from 1 times G",
                "2.5");
    args.option("texture-gate", "LO,HI",
                "the texture fades in with the expression's energy between LO and HI\n"
                "(sum of squared FAP displacements in eye distances; 0,0: no gate)",
                "0.02,0.1");
    args.option(
        "texture-gate-by", "region|face",
        "region: the forehead's gate also opens with the brows' own energy, the\n"
        "eyes' with the brows' or the lids' (frowns, squints); face: one gate for the whole face",
        "region");
    args.flag("no-rest",
              "do not divide the ratio by the model's prediction at rest (zero FAPs): the\n"
              "model's bias then shows on a calm face");
    args.option("eye-margin", "F", "ratio-free margin around the eyes, in eye distances", "0.1");
    args.option("mouth-margin", "F",
                "ratio-free margin around the mouth interior, in eye distances", "0.06");
    args.option("skin", "LO,HI",
                "the ratio fades out where the performer's neutral is darker than these fractions "
                "of its median (hair, brows); 0 disables",
                "0.55,0.75");
    args.option("hair-margin", "F",
                "above the brows, the ratio also fades out within F eye distances of the\n"
                "performer's hair (a fringe's moving edge); 0 disables",
                "0.3");
    args.option("edge-margin", "F",
                "the ratio fades in from the face outline over this many eye distances", "0.2");
    args.option("shading", "portrait|grey",
                "where the texture darkens the portrait: portrait: each channel as the\n"
                "portrait's own shadows darken its skin (their hue); grey: the three alike",
                "portrait");
    args.flag("no-mouth", "do not draw the cavity of an opened mouth");
    args.flag("no-lids", "do not draw the lid over a closing eye");
    args.option("response", "auto|off",
                "auto: measure at enrolment how much of each FAP group's movement\n"
                "(brows, mouth width, corners, lips, jaw, raised upper lids) dlib reads back off\n"
                "this portrait's renders, and move its mesh by the inverse (1-1.5x), so the\n"
                "avatar's features move as far as the performer's (a narrowing mouth's and\n"
                "its falling corners' gains fade out as the lips part 0.2-0.6 MNS); off: the FAPs\n"
                "as given",
                "auto");
    args.option(
        "mouth-units", "face|mns",
        "with --drive: face: the jaw and the lips move the portrait by the\n"
        "performer's movement times the ratio of the two faces' eye separations (its size);\n"
        "mns: in the portrait's own mouth-nose separation, as MPEG-4 (--faps always does)",
        "face");
    args.option(
        "lid-units", "face|irisd",
        "with --drive: face: a portrait whose eyes are narrower, for its size, than the\n"
        "performer's moves its lids by the performer's movement times the ratio of the two\n"
        "faces' eye separations, never past shut; irisd: in each face's own eye opening,\n"
        "as MPEG-4 (--faps always does)",
        "face");
    args.option(
        "brow-units", "face|ens",
        "with --drive: face: the brows move the portrait by the performer's movement times\n"
        "the ratio of the two faces' eye separations (its size); ens: in the portrait's own\n"
        "eye-nose separation, as MPEG-4 (--faps always does)",
        "face");
    args.option("feather", "F", "composite feather, in eye distances", "0.05");
    args.option("head-roll", "DEG",
                "the avatar's head tilts with the performer's, up to DEG degrees (0: never)", "12");
    args.option("head-yaw", "DEG",
                "the avatar's head turns left and right with the performer's (FAP 49, the\n"
                "3D mean face's measure), up to DEG degrees (0: never)",
                "15");
    args.option("head-pitch", "DEG",
                "the avatar's head nods with the performer's (FAP 48), up to DEG degrees\n"
                "(0: never)",
                "10");
    args.option("oversample", "F", "Btemp resolution over the target's own", "2");
    args.option("fps", "F", "frame rate of an output video (default: the input's)");
    args.option("landmarks", "PATH", "dlib's 68-point shape predictor",
                "/usr/share/dlib/shape_predictor_68_face_landmarks.dat");
    args.flag("json", "print the summary as JSON on stdout");
    args.option("max-target-megapixels", "N",
                "refuse a larger target (read from its header, before decoding)", "40");
    args.option("max-model-mb", "N", "refuse a larger model (read from its header, before loading)",
                "512");
    return args;
}

Result<SynthSettings> synthSettings(const cli::Parser &args) {
    if (!args.has("model") || !args.has("target") || !args.has("out")) {
        return usage("--model, --target and --out are required (see ftd-synth --help)");
    }
    if (args.has("faps") == args.has("drive"))
        return usage("give exactly one of --faps and --drive");
    SynthSettings s;
    synth::SynthOptions &opts = s.opts;
    synth::EnrolOptions &enrol = s.enrol;
    s.targetLimits.raisedBy = "--max-target-megapixels";
    try {
        s.targetLimits.maxPixels = args.getInt("max-target-megapixels", 1, 1000) * 1'000'000;
        s.maxModelMb = args.getInt("max-model-mb", 1, 16384);
        auto method = synth::parseMethod(args.get("method"));
        if (!method) throw std::runtime_error("--method: " + method.error().message);
        opts.method = *method;
        auto mode = synth::parseRatioMode(args.get("ratio"));
        if (!mode) throw std::runtime_error("--ratio: " + mode.error().message);
        opts.transfer.mode = *mode;
        opts.transfer.blurSigma = args.getDouble("ratio-blur", 0, 50);
        double lo = 0, hi = 0;
        const std::string lim = args.get("ratio-limits");
        if (!parsePair(lim, lo, hi) || !(lo > 0 && lo <= 1 && hi >= 1 && hi <= 16)) {
            throw std::runtime_error(
                "--ratio-limits: expected LO,HI with 0 < LO <= 1 <= HI <= 16, got '" + lim + "'");
        }
        opts.transfer.minRatio = lo;
        opts.transfer.maxRatio = hi;
        opts.transfer.normaliseGain = !args.isSet("no-gain");
        opts.transfer.restIsOne = !args.isSet("no-rest");
        opts.transfer.broadSigma = args.getDouble("ratio-broad", 0, 2);
        opts.transfer.textureGain = args.getDouble("texture-gain", 0, 4);
        {
            double glo = 0, ghi = 0;
            const std::string gate = args.get("texture-gate");
            if (!parsePair(gate, glo, ghi) || !(glo >= 0 && ghi >= 0 && ghi <= 10)) {
                throw std::runtime_error(
                    "--texture-gate: expected LO,HI with 0 <= LO, HI <= 10, got '" + gate + "'");
            }
            opts.transfer.gateLow = glo;
            opts.transfer.gateHigh = ghi;
            const std::string by = args.get("texture-gate-by");
            if (by != "region" && by != "face") {
                throw std::runtime_error("--texture-gate-by: expected 'region' or 'face', got '" +
                                         by + "'");
            }
            opts.transfer.gatePerRegion = by == "region";
        }
        opts.transfer.eyeMargin = args.getDouble("eye-margin", 0, 0.9);
        opts.transfer.mouthMargin = args.getDouble("mouth-margin", 0, 0.9);
        opts.transfer.edgeMargin = args.getDouble("edge-margin", 0, 0.9);
        opts.transfer.hairMargin = args.getDouble("hair-margin", 0, 0.9);
        const std::string skin = args.get("skin");
        if (skin == "0") {
            opts.transfer.skinLow = opts.transfer.skinHigh = 0;
        } else if (!parsePair(skin, lo, hi) || !(lo >= 0 && hi >= lo && hi < 1)) {
            throw std::runtime_error("--skin: expected LO,HI with 0 <= LO <= HI < 1, or 0, got '" +
                                     skin + "'");
        } else {
            opts.transfer.skinLow = lo;
            opts.transfer.skinHigh = hi;
        }
        opts.mouthCavity = !args.isSet("no-mouth");
        opts.eyeLids = !args.isSet("no-lids");
        if (args.get("shading") != "portrait" && args.get("shading") != "grey") {
            return usage("--shading: '" + args.get("shading") + "' is not portrait or grey");
        }
        opts.portraitShading = args.get("shading") == "portrait";
        if (args.get("response") != "auto" && args.get("response") != "off") {
            return usage("--response: '" + args.get("response") + "' is not auto or off");
        }
        if (args.get("mouth-units") != "face" && args.get("mouth-units") != "mns") {
            return usage("--mouth-units: '" + args.get("mouth-units") + "' is not face or mns");
        }
        opts.mouthByEyeSeparation = args.get("mouth-units") == "face";
        if (args.get("lid-units") != "face" && args.get("lid-units") != "irisd") {
            return usage("--lid-units: '" + args.get("lid-units") + "' is not face or irisd");
        }
        opts.lidsByEyeSeparation = args.get("lid-units") == "face";
        if (args.get("brow-units") != "face" && args.get("brow-units") != "ens") {
            return usage("--brow-units: '" + args.get("brow-units") + "' is not face or ens");
        }
        opts.browsByEyeSeparation = args.get("brow-units") == "face";
        opts.featherSigma = args.getDouble("feather", 0, 0.5);
        opts.maxRollDegrees = args.getDouble("head-roll", 0, 30);
        opts.maxYawDegrees = args.getDouble("head-yaw", 0, 30);
        opts.maxPitchDegrees = args.getDouble("head-pitch", 0, 30);
        opts.oversample = args.getDouble("oversample", 0.25, 4);
        if (args.has("face")) enrol.face = static_cast<int>(args.getInt("face", 0, 1000));
        if (args.has("detect-scale"))
            enrol.detectScales = {args.getDouble("detect-scale", 0.05, 4)};
        s.sheetRows = static_cast<int>(args.getInt("sheet-rows", 1, 40));
        if (args.has("first-frames"))
            s.firstFrames = static_cast<int>(args.getInt("first-frames", 1, 100'000'000));
        s.stride = static_cast<int>(args.getInt("stride", 1, 1000));
        if (args.has("neutral-frame"))
            s.neutralFrame = static_cast<int>(args.getInt("neutral-frame", 0, 100'000'000));
        if (args.has("fps")) s.outFps = args.getDouble("fps", 0.1, 1000);
        auto pose = mpeg4::parsePoseRemoval(args.get("pose"));
        if (!pose) throw std::runtime_error("--pose: " + pose.error().message);
        s.poseRemoval = *pose;
        s.fovDegrees = args.getDouble("fov", 0, mpeg4::kMaxHorizontalFovDegrees);
    } catch (const std::exception &e) {
        return usage(e.what());
    }
    if (args.has("report") && !args.has("drive")) {
        return usage(
            "--report compares the avatar with the performer's video: it needs --drive VIDEO");
    }
    if (opts.method == synth::Method::Liu && !args.has("drive")) {
        return usage("--method liu needs the performer's frames: use --drive VIDEO");
    }
    if (!FrameSink::accepts(args.get("out"))) {
        return usage("--out " + args.get("out") +
                     ": expected a video (.mp4, .avi, .mkv, .mov) or a folder for PNGs");
    }
    return s;
}

}  // namespace ftd::tools
