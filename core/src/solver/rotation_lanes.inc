// Warm-started quaternion lanes (see rotation_batch.h) for one register width: included by
// rotation.cpp once per width, inside a namespace, with CLEAVE_LANE_WIDTH = doubles per register.
// Not a header: no include guard, meant to be compiled more than once (with different targets).

// W lanes in one register (GCC/Clang vector extension): element-wise IEEE operations, so each lane
// computes exactly what the scalar expression computes; comparisons give all-ones/zero masks.
constexpr int W = CLEAVE_LANE_WIDTH;
constexpr int H = kRotationBatch / W;  // registers per batch: independent chains the CPU overlaps
static_assert(kRotationBatch % W == 0, "a batch is a whole number of registers");
using V = double __attribute__((vector_size(8 * W)));
using M = long long __attribute__((vector_size(8 * W)));

inline V pick(M mask, V a, V b) { return (V)(((M)a & mask) | ((M)b & ~mask)); }  // mask ? a : b
inline V absolute(V x) { return (V)((M)x & 0x7fffffffffffffffLL); }
inline M maxBits(M m, M b) {  // lane-wise max of non-negative 64-bit integers
  const M greater = b > m;
  return (b & greater) | (m & ~greater);
}
inline bool anyLane(M m) {
  long long any = 0;
  for (int l = 0; l < W; ++l) any |= m[l];
  return any != 0;
}
inline V load(const double* p) {
  V v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

// One batch of kRotationBatch lanes, W per register. Lanes with active = 0 from the start (padding,
// or a zero or non-finite A) hold the identity matrix and keep their quaternion; their arithmetic
// stays finite, so the batch raises no FP exception either. With Newton, a lane whose Hessian is
// safely positive definite takes Newton's step instead of Müller's and stops once that step is below
// kNewtonStop; active then marks the lanes that did not converge.
template <bool Newton>
void iterate(const V (&a)[9][H], V (&q)[4][H], M (&active)[H], int iterations) {
  for (int it = 0; it < iterations; ++it) {
    V wx[H], wy[H], wz[H], theta2[H];
    [[maybe_unused]] M newtonStep[H];
    for (int h = 0; h < H; ++h) {
      const V w = q[0][h], x = q[1][h], y = q[2][h], z = q[3][h];
      // R = rotation matrix of the unit quaternion (w, x, y, z).
      const V tx = 2 * x, ty = 2 * y, tz = 2 * z;
      const V twx = tx * w, twy = ty * w, twz = tz * w, txx = tx * x, txy = ty * x, txz = tz * x;
      const V tyy = ty * y, tyz = tz * y, tzz = tz * z;
      const V r00 = 1 - (tyy + tzz), r01 = txy - twz, r02 = txz + twy;
      const V r10 = txy + twz, r11 = 1 - (txx + tzz), r12 = tyz - twx;
      const V r20 = txz - twy, r21 = tyz + twx, r22 = 1 - (txx + tyy);
      // Columns of A: (a[3i], a[3i+1], a[3i+2]) (column-major).
      const V A00 = a[0][h], A10 = a[1][h], A20 = a[2][h], A01 = a[3][h], A11 = a[4][h], A21 = a[5][h],
               A02 = a[6][h], A12 = a[7][h], A22 = a[8][h];
      // Müller et al. 2016 (MIG): ω = Σ r_i × a_i / (|Σ r_i · a_i| + ε), ε = 1e-9 (relative: |A|max = 1).
      const V ox = (r10 * A20 - r20 * A10) + (r11 * A21 - r21 * A11) + (r12 * A22 - r22 * A12);
      const V oy = (r20 * A00 - r00 * A20) + (r21 * A01 - r01 * A21) + (r22 * A02 - r02 * A22);
      const V oz = (r00 * A10 - r10 * A00) + (r01 * A11 - r11 * A01) + (r02 * A12 - r12 * A02);
      const V traceRA = (r00 * A00 + r10 * A10 + r20 * A20) + (r01 * A01 + r11 * A11 + r21 * A21) +
                         (r02 * A02 + r12 * A12 + r22 * A22);
      const V inv = 1.0 / (absolute(traceRA) + 1e-9);
      wx[h] = ox * inv;
      wy[h] = oy * inv;
      wz[h] = oz * inv;
      theta2[h] = wx[h] * wx[h] + wy[h] * wy[h] + wz[h] * wz[h];
      if constexpr (Newton) {
        // Newton on SO(3): ω = H⁻¹ g with g = Σ r_i × a_i and H = tr(M)·I − sym(M), M = A Rᵀ, the
        // Hessian of tr(Rᵀ A) along exp(ω)·R (Müller's step takes H ≈ |tr M|·I).
        const V m00 = A00 * r00 + A01 * r01 + A02 * r02, m11 = A10 * r10 + A11 * r11 + A12 * r12;
        const V m22 = A20 * r20 + A21 * r21 + A22 * r22;
        const V s01 = 0.5 * ((A00 * r10 + A01 * r11 + A02 * r12) + (A10 * r00 + A11 * r01 + A12 * r02));
        const V s02 = 0.5 * ((A00 * r20 + A01 * r21 + A02 * r22) + (A20 * r00 + A21 * r01 + A22 * r02));
        const V s12 = 0.5 * ((A10 * r20 + A11 * r21 + A12 * r22) + (A20 * r10 + A21 * r11 + A22 * r12));
        const V h00 = m11 + m22, h11 = m00 + m22, h22 = m00 + m11;  // H's diagonal; off-diagonal −s
        const V c00 = h11 * h22 - s12 * s12, c11 = h00 * h22 - s02 * s02, c22 = h00 * h11 - s01 * s01;
        const V c01 = s02 * s12 + s01 * h22, c02 = s01 * s12 + s02 * h11, c12 = s01 * s02 + s12 * h00;
        const V det = h00 * c00 - (s01 * c01 + s02 * c02);
        const V trace = h00 + h11 + h22;
        // Positive definite (Sylvester) with det above 1e-9·tr³ (|a_ij| ≤ 1): near a maximum, away from
        // the rank-1 and tied-reflection cases where the maximiser is not unique.
        const M pd = (h00 > 0.0) & (c22 > 0.0) & (det > 1e-9 * (trace * trace * trace));
        const V invDet = 1.0 / pick(pd, det, V{} + 1.0);
        const V nx = (c00 * ox + c01 * oy + c02 * oz) * invDet;
        const V ny = (c01 * ox + c11 * oy + c12 * oz) * invDet;
        const V nz = (c02 * ox + c12 * oy + c22 * oz) * invDet;
        const V n2 = nx * nx + ny * ny + nz * nz;
        // Newton's step where it is at most 0.5 rad (inside its quadratic basin), Müller's otherwise.
        const M take = pd & (n2 <= 0.25);
        wx[h] = pick(take, nx, wx[h]);
        wy[h] = pick(take, ny, wy[h]);
        wz[h] = pick(take, nz, wz[h]);
        theta2[h] = pick(take, n2, theta2[h]);
        newtonStep[h] = take;
      }
    }
    // Converged: a step below 1e-15 rad changes nothing in double precision; the lane stops.
    M big[H], anyActive{}, anyBig{};
    for (int h = 0; h < H; ++h) {
      active[h] = active[h] & ~(M)(theta2[h] < 1e-30);
      big[h] = active[h] & ~(M)(theta2[h] < 1.0 / 256.0);
      anyActive |= active[h];
      anyBig |= big[h];
    }
    if (!anyLane(anyActive)) break;
    const bool large = anyLane(anyBig);
    // exp(ω) = (cos(θ/2), sin(θ/2)·ω/θ), θ = |ω|: cos(θ/2) and sin(θ/2)/θ from θ² by the Taylor series
    // in h = θ/2 below θ = 1/16 (first omitted terms below 3e-18 relative, i.e. under an ulp), with no
    // sqrt or division; libm above (rare once warm-started).
    V c[H], s[H];
    for (int h = 0; h < H; ++h) {
      const V h2 = 0.25 * theta2[h];
      constexpr double k2 = 1.0 / 2, k12 = 1.0 / 12, k30 = 1.0 / 30, k56 = 1.0 / 56;
      constexpr double k6 = 1.0 / 6, k20 = 1.0 / 20, k42 = 1.0 / 42, k72 = 1.0 / 72;
      c[h] = 1.0 - h2 * k2 * (1.0 - h2 * k12 * (1.0 - h2 * k30 * (1.0 - h2 * k56)));
      s[h] = 0.5 * (1.0 - h2 * k6 * (1.0 - h2 * k20 * (1.0 - h2 * k42 * (1.0 - h2 * k72))));
    }
    if (large) {
      for (int h = 0; h < H; ++h)
        for (int l = 0; l < W; ++l) {
          if (!big[h][l]) continue;
          const double theta = std::sqrt(theta2[h][l]);
          c[h][l] = std::cos(0.5 * theta);
          s[h][l] = std::sin(0.5 * theta) / theta;
        }
    }
    for (int h = 0; h < H; ++h) {
      const V w = q[0][h], x = q[1][h], y = q[2][h], z = q[3][h];
      // q ← exp(ω)·q (Hamilton product).
      const V ux = s[h] * wx[h], uy = s[h] * wy[h], uz = s[h] * wz[h];
      const V rw = c[h] * w - (ux * x + uy * y + uz * z);
      const V rx = c[h] * x + w * ux + (uy * z - uz * y);
      const V ry = c[h] * y + w * uy + (uz * x - ux * z);
      const V rz = c[h] * z + w * uz + (ux * y - uy * x);
      // |exp(ω)| = |q| = 1 to round-off, so |r|² = 1 + δ with δ ~ 1e-16: one Newton step for
      // 1/√(1 + δ), (3 − |r|²)/2, leaves |q| − 1 at O(δ²), without a sqrt or a division.
      const V n = 0.5 * (3.0 - (rw * rw + rx * rx + ry * ry + rz * rz));
      q[0][h] = pick(active[h], rw * n, w);
      q[1][h] = pick(active[h], rx * n, x);
      q[2][h] = pick(active[h], ry * n, y);
      q[3][h] = pick(active[h], rz * n, z);
      // Newton's error after a step of θ is O(θ²): below kNewtonStop the lane is exact to rounding.
      if constexpr (Newton) active[h] = active[h] & ~(newtonStep[h] & (M)(theta2[h] < kNewtonStop * kNewtonStop));
    }
    // Every lane stopped on this step: the next pass would only find that out (same bits, one pass less).
    if constexpr (Newton) {
      M stillActive{};
      for (int h = 0; h < H; ++h) stillActive |= active[h];
      if (!anyLane(stillActive)) break;
    }
  }
}

// The batch (contract: solveRotationLanes in rotation_batch.h), a register of W lanes at a time:
// the start quaternion and the scaling by max|a_ij| lane-wise on the bit patterns (no floating-point
// compare, so NaN lanes raise nothing), the iterations, then the quaternions and their rotation
// matrices back into the rows. The rare lanes (a start that is not unit to 1e-8, a subnormal scale)
// take the scalar code afterwards. With Newton, `iterations` is the most taken, and a lane that has
// not converged by then gets rotationBySvd's answer.
template <bool Newton>
void solveLanes(RotationLanes& lanes, int iterations) {
  constexpr long long kAbs = 0x7fffffffffffffffLL;
  V a[9][H], q[4][H];
  M act[H], tiny[H], oddStart[H], anyTiny{}, anyOddStart{};
  for (int h = 0; h < H; ++h) {
    // The start: the identity where the warm start is not finite or max|c| ≤ 1e-150 (below that |q|²
    // underflows and normalising would divide by zero); one Newton step for 1/√|q|² where |q|² is
    // within 1e-8 of 1; q.normalized() (below) otherwise.
    V s[4];
    for (int e = 0; e < 4; ++e) s[e] = load(lanes.q[e] + h * W);
    const M sBits = maxBits(maxBits((M)s[0] & kAbs, (M)s[1] & kAbs), maxBits((M)s[2] & kAbs, (M)s[3] & kAbs));
    const M usable = (sBits < (long long)kInfBits) & (sBits > (long long)kStartFloorBits);
    for (int e = 0; e < 4; ++e) s[e] = pick(usable, s[e], V{} + (e == 0 ? 1.0 : 0.0));
    // |q|² in Eigen's squaredNorm order for the coefficients (x, y, z, w): (x² + z²) + (y² + w²).
    const V n2 = (s[1] * s[1] + s[3] * s[3]) + (s[2] * s[2] + s[0] * s[0]);
    const M nearUnit = ((M)(n2 - 1.0) & kAbs) < (long long)kUnitNormSlackBits;
    oddStart[h] = usable & ~nearUnit;
    anyOddStart |= oddStart[h];
    const V newton = pick(nearUnit, 0.5 * (3.0 - n2), V{} + 1.0);
    for (int e = 0; e < 4; ++e) q[e][h] = s[e] * newton;
    // scale = max|a_ij|; active where A is finite and non-zero (inactive lanes hold the identity).
    // One division instead of nine where 1/scale is finite (scale ≥ 2⁻¹⁰⁰⁰); entries then lie in
    // [-1, 1] up to an ulp, which changes nothing (only the relative ε depends on the scale).
    // (A tree of maxima, not a chain: the max of integers is exact in any order, and the tree is shorter.)
    V m[9];
    M b[9];
    for (int e = 0; e < 9; ++e) {
      m[e] = load(lanes.a[e] + h * W);
      b[e] = (M)m[e] & kAbs;
    }
    const M aBits = maxBits(maxBits(maxBits(b[0], b[1]), maxBits(b[2], b[3])),
                            maxBits(maxBits(maxBits(b[4], b[5]), maxBits(b[6], b[7])), b[8]));
    act[h] = (aBits < (long long)kInfBits) & (aBits != 0);
    tiny[h] = act[h] & (aBits < (long long)kTinyScaleBits);
    anyTiny |= tiny[h];
    const V inv = 1.0 / pick(act[h] & ~tiny[h], (V)aBits, V{} + 1.0);
    for (int e = 0; e < 9; ++e) a[e][h] = pick(act[h], m[e], V{} + (e % 4 == 0 ? 1.0 : 0.0)) * inv;
  }
  if (anyLane(anyOddStart))
    for (int h = 0; h < H; ++h)
      for (int l = 0; l < W; ++l) {
        if (!oddStart[h][l]) continue;
        const int k = h * W + l;
        const Quat n = Quat(lanes.q[0][k], lanes.q[1][k], lanes.q[2][k], lanes.q[3][k]).normalized();
        q[0][h][l] = n.w();
        q[1][h][l] = n.x();
        q[2][h][l] = n.y();
        q[3][h][l] = n.z();
      }
  if (anyLane(anyTiny))  // subnormal scale: 1/scale overflows, divide instead (A / scale, as normalised)
    for (int h = 0; h < H; ++h)
      for (int l = 0; l < W; ++l) {
        if (!tiny[h][l]) continue;
        const int k = h * W + l;
        double entries[9];
        for (int e = 0; e < 9; ++e) entries[e] = lanes.a[e][k];
        const double scale = std::bit_cast<double>(maxAbsBits(entries, 9));
        for (int e = 0; e < 9; ++e) a[e][h][l] = entries[e] / scale;
      }
  iterate<Newton>(a, q, act, iterations);
  if constexpr (Newton) {
    M anyLeft{};
    for (int h = 0; h < H; ++h) anyLeft |= act[h];
    if (anyLane(anyLeft))
      for (int h = 0; h < H; ++h)
        for (int l = 0; l < W; ++l) {
          if (!act[h][l]) continue;
          const int k = h * W + l;
          Mat3 m;
          for (int e = 0; e < 9; ++e) m.data()[e] = lanes.a[e][k];
          const Quat n = Quat(rotationBySvd(m)).normalized();
          q[0][h][l] = n.w();
          q[1][h][l] = n.x();
          q[2][h][l] = n.y();
          q[3][h][l] = n.z();
        }
  }
  for (int h = 0; h < H; ++h) {
    // R = the rotation matrix of q, with Eigen's Quaternion::toRotationMatrix formula (same operations
    // in the same order), column-major entries.
    const V w = q[0][h], x = q[1][h], y = q[2][h], z = q[3][h];
    const V tx = 2 * x, ty = 2 * y, tz = 2 * z;
    const V twx = tx * w, twy = ty * w, twz = tz * w, txx = tx * x, txy = ty * x, txz = tz * x;
    const V tyy = ty * y, tyz = tz * y, tzz = tz * z;
    const V r[9] = {1 - (tyy + tzz), txy + twz, txz - twy,   // column 0
                    txy - twz, 1 - (txx + tzz), tyz + twx,   // column 1
                    txz + twy, tyz - twx, 1 - (txx + tyy)};  // column 2
    for (int e = 0; e < 9; ++e) std::memcpy(lanes.r[e] + h * W, &r[e], sizeof r[e]);
    for (int e = 0; e < 4; ++e) std::memcpy(lanes.q[e] + h * W, &q[e][h], sizeof q[e][h]);
  }
}

void solve(RotationLanes& lanes, int iterations) { solveLanes<false>(lanes, iterations); }
void solveNewton(RotationLanes& lanes, int iterations) { solveLanes<true>(lanes, iterations); }
