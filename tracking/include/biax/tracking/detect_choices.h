#pragma once
// The detection's choices (DetectOptions' detect.* keys that take a name), each an enum with its
// TOML names in one table (common/choice.h): the configuration keys' choices, the echoed
// configuration and the error messages listing the choices all read it.
#include <span>

#include "biax/common/choice.h"

namespace biax::tracking {

// How the rough circles are found (detect.candidates): dark round blobs of a downscaled copy, or
// cv::HoughCircles over the whole frame.
enum class CandidateMethod { blobs, hough };
// cv::HoughCircles' method (detect.hough_method): cv::HOUGH_GRADIENT or cv::HOUGH_GRADIENT_ALT.
enum class HoughMethod { gradient, gradient_alt };
// The sub-pixel refinement (detect.refine_method) and the blob finder's fallback
// (detect.fallback); see DetectOptions.
enum class RefineMethod { rays, moments };
enum class CandidateFallback { distance, hough, none };
enum class RadiusMethod { class_profile, profile, crossing };
// How pixel values relate to radiance (detect.response): the sRGB curve of camera JPEG and PNG
// files (common/srgb.h), linear (raw or scientific sensors), or a pure power (response_gamma).
enum class Response { srgb, linear, gamma };
// The level that splits the sticker image into dark components (detect.candidate_threshold):
// Otsu's over the whole frame, or each pixel against its own face (stickers lighter than black,
// which the first puts with the faces); automatic: the one that detects more stickers on the
// sequence's first frame (choose_candidate_threshold).
enum class CandidateThreshold { automatic, otsu, bright };

inline constexpr ChoiceName<CandidateMethod> kCandidateMethodNames[] = {{CandidateMethod::blobs, "blobs"},
                                                                        {CandidateMethod::hough, "hough"}};
inline constexpr ChoiceName<HoughMethod> kHoughMethodNames[] = {{HoughMethod::gradient, "gradient"},
                                                                {HoughMethod::gradient_alt, "gradient_alt"}};
inline constexpr ChoiceName<RefineMethod> kRefineMethodNames[] = {{RefineMethod::rays, "rays"},
                                                                  {RefineMethod::moments, "moments"}};
inline constexpr ChoiceName<CandidateFallback> kCandidateFallbackNames[] = {
    {CandidateFallback::distance, "distance"}, {CandidateFallback::hough, "hough"}, {CandidateFallback::none, "none"}};
inline constexpr ChoiceName<RadiusMethod> kRadiusMethodNames[] = {
    {RadiusMethod::class_profile, "class_profile"}, {RadiusMethod::profile, "profile"}, {RadiusMethod::crossing, "crossing"}};
inline constexpr ChoiceName<Response> kResponseNames[] = {
    {Response::srgb, "srgb"}, {Response::linear, "linear"}, {Response::gamma, "gamma"}};
inline constexpr ChoiceName<CandidateThreshold> kCandidateThresholdNames[] = {
    {CandidateThreshold::automatic, "auto"}, {CandidateThreshold::otsu, "otsu"}, {CandidateThreshold::bright, "bright"}};

constexpr std::span<const ChoiceName<CandidateMethod>> choice_names(CandidateMethod) { return kCandidateMethodNames; }
constexpr std::span<const ChoiceName<HoughMethod>> choice_names(HoughMethod) { return kHoughMethodNames; }
constexpr std::span<const ChoiceName<RefineMethod>> choice_names(RefineMethod) { return kRefineMethodNames; }
constexpr std::span<const ChoiceName<CandidateFallback>> choice_names(CandidateFallback) { return kCandidateFallbackNames; }
constexpr std::span<const ChoiceName<RadiusMethod>> choice_names(RadiusMethod) { return kRadiusMethodNames; }
constexpr std::span<const ChoiceName<Response>> choice_names(Response) { return kResponseNames; }
constexpr std::span<const ChoiceName<CandidateThreshold>> choice_names(CandidateThreshold) { return kCandidateThresholdNames; }

}  // namespace biax::tracking
