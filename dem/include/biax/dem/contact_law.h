#pragma once
// The contact law: simplified Hertz–Mindlin as PFC's "hertz" model (Itasca, PFC 2D/3D manuals,
// "Hertz-Mindlin contact model"), applied to the cross-section of a 2D prism.
//
//   normal     Fn = K * delta^1.5,   K = (2 G sqrt(2 Rt)) / (3 (1 - nu)),   Rt = 2 R* ,
//              R* = RA RB / (RA + RB)   (particle-particle),   R* = RA   (particle-wall: the flat
//              limit RB -> infinity of the same formula, so the wall is one more body of zero
//              curvature). With Rt = 2R* this is exactly classical Hertz, K = 4/3 E* sqrt(R*),
//              E* = G / (1 - nu) for two bodies of the same material; it is also what LAMMPS'
//              `pair granular hertz/material` computes, so the two codes integrate the same law.
//   tangential ks = 2 (3 (1 - nu) G^2 Rt)^(1/3) / (2 - nu) * Fn^(1/3)   (Mindlin, no slip)
//              incremental: fs <- fs - ks * (v_rel . t) dt, capped at |fs| <= mu Fn (Coulomb).
//              fs is stored as a scalar along the contact tangent t = perp(n), so it turns with
//              the contact frame (a rigid rotation of the pair rotates its shear force with it).
//
// Thickness. The force law is the 3D Hertz law between the two cross-sections (as in PFC2D, whose
// "2D" balls are disks of unit thickness with the 3D contact law); the prism thickness t enters
// the mass, the inertia and every stress (force / (length * t)), not the force law. G is thus the
// constant of this law, calibrated against the experiment.
//
// Polygons. R_A, R_B are the INSCRIBED radii (the study sizes polygons by their inscribed diameter, docs/physics.md "The experiment"), so
// an Nc-gon with Nc -> infinity tends to the disk of the same radius and G means the same for
// disks and polygons. A pair is ONE contact with one shear spring, whatever its manifold: with
// overlaps delta_k (k = 1..2, deepest delta_max) the pair's normal force is K delta_max^1.5,
// applied at the point c = sum w_k p_k with weights w_k = delta_k^1.5 / sum delta_j^1.5. A flat
// face pressed evenly carries the stiffness of one contact; tilted, the force centre moves towards
// the deeper end, so the contact resists rotation until the centre reaches the face end: the
// tipping moment Fn * (face length / 2) of a real flat contact. The weights are continuous when a
// point lifts off (its weight goes to zero), so a face contact turns smoothly into a corner one.
#include "biax/dem/material.h"

namespace biax::dem {

// Precomputed constants of the law for one material (G, nu).
struct HertzMindlin {
  double normal_factor = 0;      // K / sqrt(R*) = (4/3) G / (1 - nu)
  double tangential_factor = 0;  // ks / (R* Fn)^(1/3) = 2 (6 (1 - nu) G^2)^(1/3) / (2 - nu)
  // With Fn = K delta^1.5, (R* Fn)^(1/3) = normal_factor^(1/3) sqrt(R* delta): ks from the same
  // square root as Fn, without a cube root in the hot loop.
  double tangential_root_factor = 0;  // tangential_factor * normal_factor^(1/3)
};

HertzMindlin make_hertz_mindlin(const Material& material);

// R* of a pair from the two (inscribed) radii; pass a non-positive rb for a wall.
inline double effective_radius(double ra, double rb) { return rb > 0 ? ra * rb / (ra + rb) : ra; }

// Fn = K delta^1.5 for overlap delta >= 0 (0 for delta <= 0).
double hertz_normal_force(const HertzMindlin& law, double effective_radius, double overlap);
// dFn/d delta = 1.5 K sqrt(delta): the tangent normal stiffness (used for the time step and the
// servo gain).
double hertz_normal_stiffness(const HertzMindlin& law, double effective_radius, double overlap);
// Mindlin ks at normal force fn.
double mindlin_tangential_stiffness(const HertzMindlin& law, double effective_radius, double fn);

}  // namespace biax::dem
