// BodySettings: per-instance simulation settings, with defaults and units on every field.
#pragma once

#include <cmath>

#include "cleave/result.h"
#include "cleave/rotation.h"
#include "cleave/types.h"

namespace cleave {

// Which matrix the cluster rotation is extracted from.
enum class RotationSource {
  Apq,                  // Müller et al. 2005: R = rot(Apq)
  DeformationGradient,  // Jones et al. 2016: R = rot(F), F = Apq·Aqq⁻¹ (differs on irregular clusters)
};

struct FractureSettings {
  bool enabled = false;           // cluster splitting on/off; off costs nothing
  bool surfaces = true;           // regenerate crack surfaces by tetrahedra division (needs enabled)
  double toughness = 0.2;         // a cluster is a candidate when σ₁ − 1 exceeds this (dimensionless strain)
  double compressiveToughness = 0;  // > 0: a cluster squashed past 1 − σ₃ > this (dimensionless) is a candidate
                                    // too and splits along its squash axis (0 = the paper: tension only)
  double deformationLimit = 0.6;  // clusters past σ₁ − 1 > this (dimensionless) break too, even if not the most
                                  // stretched, and whatever their history (cooling, below minClusterSize)
  int maxSplitsPerStep = 64;      // budget: at most this many clusters (broken + propagated) split per step
  int maxCracksPerStep = 64;      // budget: at most this many crack planes per step (the rest wait for later steps)
  int maxDivisionPiecesPerStep = 1000000000;  // budget: pieces in the cracks' regions per step, the surface work
                                        // (the first crack always runs; later ones wait once it is spent)
  int crackSpread = 0;            // overlaps: a crack also splits clusters straddling its plane this many overlaps
                                  // beyond the broken cluster's own (0 = the paper: the clusters overlapping it)
  int minClusterSize = 4;         // particles: smaller clusters after a split break only past deformationLimit
  double crackSmoothing = 0;      // weight (dimensionless) of nearby fracture-surface normals in the crack normal (0 = paper)
  double snapRadius = 1.0;        // §5 snapping: search radius for existing fracture vertices, × the broken
                                  // cluster's rest radius (1 = anywhere in the cluster; 0 = no snapping)
  int maxPiecesPerTet = 0;        // > 0: pieces of one mesh tet past which cracks there run through its fracture
                                  // vertices instead of dividing further (0 = no bound: every crossed piece is divided)
};

// Ductile mode (Jones et al. 2016 §5): a cluster stretched past `yield` slowly takes its current
// shape as its new rest shape (volume-preserving), so the body keeps a permanent set and stretches
// further before it breaks.
struct PlasticitySettings {
  bool enabled = false;   // off by default; off costs nothing
  double yield = 0.1;     // flow starts when the elastic stretch ‖σ − 1‖ exceeds this (dimensionless)
  double flowRate = 5;    // 1/s: fraction of the excess stretch absorbed per second (capped at 1 per step)
  double hardening = 0;   // yield grows by this × accumulated plastic strain (dimensionless)
  double maxStrain = 1;   // flow stops once ‖Fᵖ − I‖ would exceed this (dimensionless)
};

struct BodySettings {
  int iterations = 10;         // shape-matching passes per substep (more = stiffer, slower)
  int substeps = 1;            // the step of dt is N solves of dt/N (each: predict, passes, velocities)
  double stiffness = 1.0;      // α ∈ [0, 1]: fraction of the way to the goal per pass
  RotationSource rotationSource = RotationSource::Apq;
  RotationMethod rotationMethod = RotationMethod::WarmNewton;  // exact; Svd is the slow reference
  int quaternionIterations = 3;  // iterations per pass of RotationMethod::WarmQuaternion (only)
  double linearGoals = 0;        // β ∈ [0, 1]: goals (β·F/∛det F + (1 − β)·R)q + c, Müller 2005's linear mode
                                 // with volume kept, so a squash bulges sideways (0 = rigid goals, the paper)
  Vec3 gravity = Vec3(0, -9.81, 0);            // m/s², Y up as in Bullet's demos
  double linearDamping = 0;                    // 1/s: velocities decay as exp(−linearDamping·dt) each step
  double maxSpeed = 1e4;                       // m/s: particle speeds are clamped to this (a safety net)
  FractureSettings fracture;
  PlasticitySettings plasticity;
};

// The accepted values of a numeric setting: [lo, hi], or (lo, hi] when loOpen. validateSettings and
// cleave-run's scene reader both take their bounds from here.
struct SettingRange {
  double lo = 0, hi = 0;
  bool loOpen = false;
  bool contains(double v) const {  // false for NaN, without raising FE_INVALID
    return (loOpen ? std::isgreater(v, lo) : std::isgreaterequal(v, lo)) && std::islessequal(v, hi);
  }
};

namespace setting_range {
inline constexpr SettingRange iterations{1, 10000};
inline constexpr SettingRange substeps{1, 1000};
inline constexpr SettingRange stiffness{0, 1};
inline constexpr SettingRange quaternionIterations{1, 100};
inline constexpr SettingRange linearGoals{0, 1};
inline constexpr SettingRange gravityComponent{-1e4, 1e4};  // m/s²
inline constexpr SettingRange linearDamping{0, 1e4};       // 1/s
inline constexpr SettingRange maxSpeed{1e-6, 1e9};         // m/s
inline constexpr SettingRange toughness{0, 1e3, true};
inline constexpr SettingRange compressiveToughness{0, 1};  // 0 = off
inline constexpr SettingRange deformationLimit{0, 1e3, true};  // and ≥ toughness
inline constexpr SettingRange maxSplitsPerStep{1, 1e6};
inline constexpr SettingRange maxCracksPerStep{1, 1e6};
inline constexpr SettingRange maxDivisionPiecesPerStep{1, 1e9};
inline constexpr SettingRange crackSpread{0, 1e6};
inline constexpr SettingRange minClusterSize{1, 1e6};
inline constexpr SettingRange crackSmoothing{0, 1};
inline constexpr SettingRange snapRadius{0, 10};
inline constexpr SettingRange maxPiecesPerTet{0, 1e6};
inline constexpr SettingRange yield{0, 1e3};
inline constexpr SettingRange flowRate{0, 1e6};            // 1/s
inline constexpr SettingRange hardening{0, 1e6};
inline constexpr SettingRange maxStrain{0, 1e3};
}  // namespace setting_range

// Success when every field lies in its range, else a message naming the first bad field, its range
// and the value given.
Result<void> validateSettings(const BodySettings& settings);

}  // namespace cleave
