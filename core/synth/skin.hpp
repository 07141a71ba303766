#pragma once
// A face's skin as the synthesis samples it: where (the quad between the eyes' outer corners and
// the mouth corners: cheeks, nose, upper lip; no eye, brow, lip or hair), its mean colour, and how
// it darkens.
//
// How it darkens is the portrait's own shading law: per channel, the slope of log(channel) on
// log(luminance) over the quad's pixels. Skin in shadow is deeper in its own hue, not grey (light
// that reaches a fold has scattered through more skin), and a painter's shadows are warmer still.
// Measured (before the scaling below; blue, green, red): the photographs of ../shared/data and
// the Mona Lisa 1.09-1.59, 1.02-1.15, 0.76-0.94; a cartoon 1.51, 1.25, 0.79; a strongly lit
// painting (s4) 1.99, 1.23, 0.63; the first frames of franck and of four performer clips
// 1.08-1.44, 1.04-1.16, 0.82-0.95. Within one face the law a still image shows is the law its
// expressions follow: on franck's neutral frame the slopes are 1.14, 1.13, 0.82, and the demo
// model's eigenERIs (each at +-2 s.d.) darken his skin by 1.14, 1.09, 0.85 times the luminance's
// change; on d3 1.44, 1.16, 0.82 against her own model's 1.45, 1.02, 0.90 (on d14 1.20, 1.08,
// 0.84 against 1.02, 1.04, 0.93: weaker).
//
// Plain functions of their arguments; thread-safe.

#include <vector>

#include <opencv2/core.hpp>

#include "core/mpeg4/feature_points.hpp"

namespace ftd::synth {

// The luminance of a BGR colour (ITU-R BT.601, as OpenCV's BGR2GRAY).
template <typename Bgr>
double luma(const Bgr &c) {
    return 0.114 * c[0] + 0.587 * c[1] + 0.299 * c[2];
}

// The quad's corners (3.7, 3.8, 8.4, 8.3), rounded to pixels of the FPs' image.
std::vector<cv::Point> skinQuad(const mpeg4::FeaturePoints &fps);

// The quad's mean BGR colour in `image` (8-bit BGR); `fallback` when the quad covers no pixel.
cv::Scalar meanSkinColour(const cv::Mat &image, const mpeg4::FeaturePoints &fps,
                          const cv::Scalar &fallback);

// The shading law (BGR slopes, each within 0.5-2), scaled so that a change of the luminance by
// a factor r, applied as channel *= 1 + w_c (r - 1), changes the skin's mean luminance by that
// factor to first order. (1, 1, 1) for grey skin and when fewer than 50 of the quad's pixels are
// usable (neither under 20 grey levels nor with a channel over 250) or they hardly vary.
cv::Vec3f skinShading(const cv::Mat &image, const mpeg4::FeaturePoints &fps);

}  // namespace ftd::synth
