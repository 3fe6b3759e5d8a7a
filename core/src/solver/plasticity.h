// Ductile mode: plastic flow of each cluster's rest shape (Jones, Chen, Bargteil, Levine 2016,
// "Ductile fracture for clustered shape matching", I3D, §5).
#pragma once

#include <vector>

#include "cleave/settings.h"

namespace cleave {

struct BodyState;

// For every cluster whose elastic stretch ‖σ − 1‖ exceeds yield + hardening·(plastic strain so far),
// moves its rest shape toward the current shape: Fᵖ ← V·diag(σᵢ^φ)·Vᵀ·Fᵖ with
// φ = min(1, flowRate·dt)·(‖σ − 1‖ − yield′)/‖σ − 1‖, rescaled to det Fᵖ = 1 (volume-preserving
// flow); flow stops when ‖Fᵖ − I‖ would exceed maxStrain. Changed clusters get new rest offsets.
void applyPlasticity(BodyState& s, const std::vector<Vec3>& rest, const PlasticitySettings& settings, double dt);

}  // namespace cleave
