#pragma once
// The biaxial test's choices (BiaxialConfig's keys that take a name), each an enum with its TOML
// names in one table (common/choice.h): the configuration keys' choices, the echoed configuration
// and the error messages listing the choices all read it. config.h says what each one does.
#include <span>

#include "biax/common/choice.h"

namespace biax::biaxial {

enum class RodShape { disk, polygon };                                       // sample.shape
enum class SampleBoundary { walls, periodic };                               // sample.boundary
enum class StressMeasure { loading_walls, opposite_walls, central_region };  // box.stress_measure
enum class LateralServo { right_wall, opposite_walls };                      // box.lateral_servo
enum class SideWalls { left_fixed, symmetric };                              // box.side_walls
enum class WallSurface { fixed, follows_sample };                            // box.wall_surface
enum class DampingVelocity { fluctuation, absolute };                        // material.damping_velocity

inline constexpr ChoiceName<RodShape> kRodShapeNames[] = {{RodShape::disk, "disk"}, {RodShape::polygon, "polygon"}};
inline constexpr ChoiceName<SampleBoundary> kSampleBoundaryNames[] = {{SampleBoundary::walls, "walls"},
                                                                      {SampleBoundary::periodic, "periodic"}};
inline constexpr ChoiceName<StressMeasure> kStressMeasureNames[] = {{StressMeasure::loading_walls, "loading_walls"},
                                                                    {StressMeasure::opposite_walls, "opposite_walls"},
                                                                    {StressMeasure::central_region, "central_region"}};
inline constexpr ChoiceName<LateralServo> kLateralServoNames[] = {{LateralServo::right_wall, "right_wall"},
                                                                  {LateralServo::opposite_walls, "opposite_walls"}};
inline constexpr ChoiceName<SideWalls> kSideWallsNames[] = {{SideWalls::left_fixed, "left_fixed"},
                                                            {SideWalls::symmetric, "symmetric"}};
inline constexpr ChoiceName<WallSurface> kWallSurfaceNames[] = {{WallSurface::fixed, "fixed"},
                                                                {WallSurface::follows_sample, "follows_sample"}};
inline constexpr ChoiceName<DampingVelocity> kDampingVelocityNames[] = {{DampingVelocity::fluctuation, "fluctuation"},
                                                                        {DampingVelocity::absolute, "absolute"}};

constexpr std::span<const ChoiceName<RodShape>> choice_names(RodShape) { return kRodShapeNames; }
constexpr std::span<const ChoiceName<SampleBoundary>> choice_names(SampleBoundary) { return kSampleBoundaryNames; }
constexpr std::span<const ChoiceName<StressMeasure>> choice_names(StressMeasure) { return kStressMeasureNames; }
constexpr std::span<const ChoiceName<LateralServo>> choice_names(LateralServo) { return kLateralServoNames; }
constexpr std::span<const ChoiceName<SideWalls>> choice_names(SideWalls) { return kSideWallsNames; }
constexpr std::span<const ChoiceName<WallSurface>> choice_names(WallSurface) { return kWallSurfaceNames; }
constexpr std::span<const ChoiceName<DampingVelocity>> choice_names(DampingVelocity) { return kDampingVelocityNames; }

}  // namespace biax::biaxial
