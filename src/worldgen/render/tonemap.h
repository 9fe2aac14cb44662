// Display mapping for 8-bit output (SPEC.md §6b: a sunlit atmosphere spans many stops, so a
// PNG needs an exposure and a tone curve; EXR output stays linear and skips this): exposure
// in stops, automatic exposure from the log-average luminance (Reinhard et al. 2002) mapped
// to middle grey, and Narkowicz's 2015 fit of the ACES filmic curve.
#pragma once

#include <cstddef>

namespace wg::render {

enum class ToneCurve {
  None,  ///< exposure scale only, values left unclamped
  Aces,  ///< Narkowicz's ACES fit, output in [0, 1]
};

/// @brief Linear scale of an exposure of `ev` stops: 2^ev.
float exposure_scale(float ev);

/// @brief Exposure (stops) that maps the image's log-average luminance to middle grey 0.18.
/// `rgb` holds `pixels` linear RGB triples. Luminance is Rec. 709 (0.2126, 0.7152, 0.0722),
/// negatives count as 0; pixels with a non-finite channel are ignored, and so is the
/// brightest 1 % of the rest, so a sun disc does not set the exposure. The log average is
/// exp(mean ln(δ + L)) − δ with δ = 1e-6, so a constant image of luminance L gives exactly
/// log2(0.18 / L). Returns 0 when nothing is left or the log average is 0 (a black image).
/// Deterministic for a given image. Cost: O(pixels) time, two floats per pixel of scratch.
float auto_exposure_ev(const float* rgb, std::size_t pixels);

/// @brief Narkowicz's ACES filmic fit x(2.51x + 0.03) / (x(2.43x + 0.59) + 0.14) clamped to
/// [0, 1]; negative and NaN inputs give 0, +inf gives 1.
float aces_filmic(float x);

/// @brief In place on `pixels` RGB triples: multiply by `scale` (see exposure_scale), then
/// apply `curve` to each channel.
void tone_map(float* rgb, std::size_t pixels, float scale, ToneCurve curve);

}  // namespace wg::render
