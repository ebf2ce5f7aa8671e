// robotlink/src/irb140_kinematics.cpp — IRB140 FK, closed-form IK (all branches), Jacobian.
//
// Derivation of the inverse (our own; the thesis listing multiplies θ2·θ3 where θ2+θ3 is
// meant). Write s = sin, c = cos, θ23 = θ2 + θ3.
//
// 1. Wrist centre. tool0's z axis is the wrist's approach axis, so the wrist centre is
//    p_wc = p_flange − d6 · R_flange·ẑ.
// 2. Arm plane. Expanding the chain up to the wrist centre:
//      p_wc = Rz(θ1) · (r, 0, h),   r = a1 + a2·s2 + d4·c23,   h = d1 + a2·c2 − d4·s23.
//    So θ1 = atan2(y, x) with r = +√(x²+y²) (front), or θ1 + π with r = −√(x²+y²) (back).
// 3. Elbow. With u = r − a1, v = h − d1:  u² + v² = a2² + d4² − 2·a2·d4·s3, hence
//      s3 = (a2² + d4² − u² − v²) / (2·a2·d4),  θ3 = asin(s3) or π − asin(s3).
// 4. Shoulder. With A = a2 − d4·s3, B = d4·c3:  u = A·s2 + B·c2,  v = A·c2 − B·s2, so
//      θ2 = atan2(A·u − B·v, A·v + B·u).
// 5. Wrist. R_flange · Ry(90°)ᵀ = Rz(θ1)·Ry(θ23) · M with M = Rx(θ4)·Ry(θ5)·Rx(θ6), whose
//    X-Y-X Euler form gives M00 = c5, M10 = s4·s5, M20 = −c4·s5, M01 = s5·s6, M02 = s5·c6:
//      θ5 = ±atan2(√(M10² + M20²), M00), θ4 = atan2(M10, −M20), θ6 = atan2(M01, M02) for θ5 > 0,
//      and (θ4 + π, −θ5, θ6 + π) for the flipped wrist. At θ5 = 0, M = Rx(θ4 + θ6).
#include "robotlink/irb140_kinematics.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/pose.h"

namespace periscope::robotlink {
namespace {

using G = Irb140Geometry;
constexpr double kPi = core::kPi;
constexpr double kTwoPi = 2.0 * core::kPi;
constexpr double kWristSingularRad = 1e-10;

// Wraps to (−π, π].
double wrapPi(double a) {
  a = std::remainder(a, kTwoPi);  // [−π, π]
  return a <= -kPi ? a + kTwoPi : a;
}

// a + π wrapped to (−π, π], for a in (−π, π].
double addPiWrapped(double a) {
  return a > 0.0 ? a - kPi : a + kPi;
}

// Brings a wrapped angle into [lo, hi] by ±2π if possible (nearest to 0 first).
double intoRange(double a, double lo, double hi) {
  if (a >= lo && a <= hi) return a;
  if (a + kTwoPi >= lo && a + kTwoPi <= hi) return a + kTwoPi;
  if (a - kTwoPi >= lo && a - kTwoPi <= hi) return a - kTwoPi;
  return a;
}

Eigen::Matrix3d rotX(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d r;
  r << 1, 0, 0, 0, c, -s, 0, s, c;
  return r;
}
Eigen::Matrix3d rotY(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d r;
  r << c, 0, s, 0, 1, 0, -s, 0, c;
  return r;
}
Eigen::Matrix3d rotZ(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d r;
  r << c, -s, 0, s, c, 0, 0, 0, 1;
  return r;
}

// Ry(90°): tool0's frame relative to the wrist frame (tool0 z along the forearm axis).
const Eigen::Matrix3d& toolRotation() {
  static const Eigen::Matrix3d r = rotY(kPi / 2.0);
  return r;
}

// Joint frames along the chain, shared by FK and the Jacobian.
struct Chain {
  Eigen::Matrix3d R_arm;                                // Rz(q1)·Ry(q2+q3)
  Eigen::Matrix3d R_wrist;                              // R_arm·Rx(q4)·Ry(q5)·Rx(q6)
  Eigen::Vector3d p_shoulder, p_elbow, p_wc, p_flange;  // mm
  Eigen::Matrix3d R_1, R_4, R_5;                        // frames whose y/x axes are J2/3, J5, J6
};

Chain chain(const JointsRad& q) {
  Chain c;
  const Eigen::Matrix3d R1 = rotZ(q[0]);
  const Eigen::Matrix3d R2 = R1 * rotY(q[1]);
  c.R_arm = R2 * rotY(q[2]);
  c.p_shoulder = R1 * Eigen::Vector3d(G::kA1_mm, 0, G::kD1_mm);
  c.p_elbow = c.p_shoulder + R2 * Eigen::Vector3d(0, 0, G::kA2_mm);
  c.p_wc = c.p_elbow + c.R_arm * Eigen::Vector3d(G::kD4_mm, 0, 0);
  c.R_1 = R1;
  c.R_4 = c.R_arm * rotX(q[3]);
  c.R_5 = c.R_4 * rotY(q[4]);
  c.R_wrist = c.R_5 * rotX(q[5]);
  c.p_flange = c.p_wc + c.R_wrist * Eigen::Vector3d(G::kD6_mm, 0, 0);
  return c;
}

}  // namespace

const JointLimits& irb140Limits() {
  using core::degToRad;
  static const JointLimits limits{
      {degToRad(-180), degToRad(-90), degToRad(-230), degToRad(-200), degToRad(-115),
       degToRad(-400)},
      {degToRad(180), degToRad(110), degToRad(50), degToRad(200), degToRad(115), degToRad(400)},
      {degToRad(150), degToRad(160), degToRad(170), degToRad(320), degToRad(400), degToRad(460)}};
  return limits;
}

Eigen::Isometry3d irb140Forward(const JointsRad& q) {
  const Chain c = chain(q);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = c.R_wrist * toolRotation();
  T.translation() = c.p_flange;
  return T;
}

bool irb140WithinReach(const Eigen::Vector3d& flange_mm, double slack_mm) {
  if (!flange_mm.allFinite()) return false;
  // The shoulder circles the J1 axis at radius kA1, height kD1; the nearest one shares the
  // flange's azimuth (or, for a point inside the circle, lies behind it).
  const double radial_mm = std::hypot(flange_mm.x(), flange_mm.y()) - G::kA1_mm;
  const double height_mm = flange_mm.z() - G::kD1_mm;
  return std::hypot(radial_mm, height_mm) <= kIrb140ShoulderToFlangeMax_mm + slack_mm;
}

IkSolutions irb140Inverse(const Eigen::Isometry3d& T_base_flange) {
  IkSolutions out;
  const JointLimits& lim = irb140Limits();
  const Eigen::Matrix3d R = T_base_flange.linear();
  const Eigen::Vector3d approach = R.col(2);
  const Eigen::Vector3d p_wc = T_base_flange.translation() - G::kD6_mm * approach;
  // R_wrist = R · Ry(90°)ᵀ: columns are (−z, y, x) of R.
  Eigen::Matrix3d R_w;
  R_w.col(0) = R.col(2);
  R_w.col(1) = R.col(1);
  R_w.col(2) = -R.col(0);

  const double rxy = std::sqrt(p_wc.x() * p_wc.x() + p_wc.y() * p_wc.y());
  // On the J1 axis (shoulder singularity) any θ1 works; 0 is returned.
  const bool on_axis = rxy <= 1e-9;
  const double theta1_front = on_axis ? 0.0 : std::atan2(p_wc.y(), p_wc.x());
  const double c1_front = on_axis ? 1.0 : p_wc.x() / rxy;
  const double s1_front = on_axis ? 0.0 : p_wc.y() / rxy;
  const double v = p_wc.z() - G::kD1_mm;
  constexpr double kA2 = G::kA2_mm, kD4 = G::kD4_mm;
  const Eigen::Vector3d w0 = R_w.col(0), w1 = R_w.col(1), w2 = R_w.col(2);

  // Sines and cosines come from the geometry rather than from the angles, so each branch
  // costs four atan2 calls (θ2, θ4, θ5, θ6) and no sin/cos.
  for (int shoulder = 0; shoulder < 2; ++shoulder) {
    const double theta1 = shoulder == 0 ? theta1_front : addPiWrapped(theta1_front);
    const double c1 = shoulder == 0 ? c1_front : -c1_front;
    const double s1 = shoulder == 0 ? s1_front : -s1_front;
    const double u = (shoulder == 0 ? rxy : -rxy) - G::kA1_mm;
    double s3 = (kA2 * kA2 + kD4 * kD4 - u * u - v * v) / (2.0 * kA2 * kD4);
    if (std::abs(s3) > 1.0 + 1e-12) continue;  // wrist centre out of reach on this side
    s3 = std::clamp(s3, -1.0, 1.0);
    const double asin3 = std::asin(s3);
    const double c3_abs = std::sqrt(std::max(0.0, 1.0 - s3 * s3));
    for (int elbow = 0; elbow < 2; ++elbow) {
      if (elbow == 1 && std::abs(s3) == 1.0) break;  // both elbow branches coincide
      // θ3 = asin(s3) (c3 ≥ 0) or π − asin(s3) (c3 ≤ 0), wrapped to (−π, π].
      const double theta3 = elbow == 0 ? asin3 : (asin3 >= 0.0 ? kPi - asin3 : -kPi - asin3);
      const double c3 = elbow == 0 ? c3_abs : -c3_abs;
      const double A = kA2 - kD4 * s3, B = kD4 * c3;
      const double y2 = A * u - B * v, x2 = A * v + B * u;
      const double theta2 = std::atan2(y2, x2);
      const double n2 =
          std::sqrt(y2 * y2 + x2 * x2);  // > 0: the wrist centre is never at the shoulder
      const double s2 = y2 / n2, c2 = x2 / n2;
      const double c23 = c2 * c3 - s2 * s3, s23 = s2 * c3 + c2 * s3;
      // Columns of R_arm = Rz(θ1)·Ry(θ23); M = R_armᵀ · R_w, only the entries needed.
      const Eigen::Vector3d a0(c1 * c23, s1 * c23, -s23), a1(-s1, c1, 0.0),
          a2(c1 * s23, s1 * s23, c23);
      const double m00 = a0.dot(w0), m10 = a1.dot(w0), m20 = a2.dot(w0);
      // atan2 rather than acos(M00): acos loses half the digits near θ5 = 0.
      const double s5 = std::sqrt(m10 * m10 + m20 * m20);
      const double theta5 = std::atan2(s5, m00);
      double theta4, theta6;
      if (s5 < kWristSingularRad) {
        // θ5 = 0: M = Rx(θ4 + θ6). θ5 = π (outside J5's ±115°, still a valid branch):
        // M = Rx(θ4 − θ6)·Ry(π).
        theta4 = 0.0;
        const double angle = std::atan2(a2.dot(w1), a1.dot(w1));
        theta6 = m00 > 0.0 ? angle : -angle;
      } else {
        theta4 = std::atan2(m10, -m20);
        theta6 = std::atan2(a0.dot(w1), a0.dot(w2));
      }
      const double j1 = intoRange(theta1, lim.min_rad[0], lim.max_rad[0]);
      const double j2 = intoRange(theta2, lim.min_rad[1], lim.max_rad[1]);
      const double j3 = intoRange(theta3, lim.min_rad[2], lim.max_rad[2]);
      for (int flip = 0; flip < 2; ++flip) {
        if (flip == 1 && s5 < kWristSingularRad) break;  // flip is the same pose
        const double q4 = flip == 0 ? theta4 : addPiWrapped(theta4);
        const double q5 = flip == 0 ? theta5 : -theta5;
        const double q6 = flip == 0 ? theta6 : addPiWrapped(theta6);
        out.solutions[static_cast<std::size_t>(out.count++)] = {
            j1, j2,
            j3, intoRange(q4, lim.min_rad[3], lim.max_rad[3]),
            q5, intoRange(q6, lim.min_rad[5], lim.max_rad[5])};
      }
    }
  }
  return out;
}

bool withinLimits(const JointsRad& q) {
  const JointLimits& lim = irb140Limits();
  for (std::size_t j = 0; j < 6; ++j) {
    if (!(q[j] >= lim.min_rad[j] && q[j] <= lim.max_rad[j])) return false;  // NaN fails too
  }
  return true;
}

std::optional<JointsRad> irb140NearestSolution(const Eigen::Isometry3d& T_base_flange,
                                               const JointsRad& current) {
  const JointLimits& lim = irb140Limits();
  const IkSolutions ik = irb140Inverse(T_base_flange);
  std::optional<JointsRad> best;
  double best_time = std::numeric_limits<double>::infinity();
  double best_sq = best_time;
  for (int i = 0; i < ik.count; ++i) {
    JointsRad q = ik.solutions[static_cast<std::size_t>(i)];
    if (std::abs(q[4]) < kWristSingularRad) {
      // Only θ4 + θ6 matters: keep J4 where it is and give the rest to J6.
      const double j4 = std::clamp(current[3], lim.min_rad[3], lim.max_rad[3]);
      q[5] = wrapPi(q[3] + q[5] - j4);
      q[3] = j4;
    }
    bool ok = true;
    double time_s = 0.0, sq = 0.0;
    for (std::size_t j = 0; j < 6 && ok; ++j) {
      const double base = q[j];
      double chosen = 0.0, chosen_d = std::numeric_limits<double>::infinity();
      for (int k = -2; k <= 2; ++k) {
        const double cand = base + k * kTwoPi;
        if (cand < lim.min_rad[j] || cand > lim.max_rad[j]) continue;
        const double d = std::abs(cand - current[j]);
        if (d < chosen_d) {
          chosen_d = d;
          chosen = cand;
        }
      }
      if (!std::isfinite(chosen_d)) {
        ok = false;
        break;
      }
      q[j] = chosen;
      time_s = std::max(time_s, chosen_d / lim.max_speed_rad_s[j]);
      sq += chosen_d * chosen_d;
    }
    if (!ok) continue;
    if (time_s < best_time - 1e-12 || (std::abs(time_s - best_time) <= 1e-12 && sq < best_sq)) {
      best_time = time_s;
      best_sq = sq;
      best = q;
    }
  }
  return best;
}

Jacobian6 irb140Jacobian(const JointsRad& q) {
  const Chain c = chain(q);
  const Eigen::Vector3d axes[6] = {Eigen::Vector3d::UnitZ(), c.R_1.col(1), c.R_1.col(1),
                                   c.R_arm.col(0),           c.R_4.col(1), c.R_5.col(0)};
  const Eigen::Vector3d points[6] = {
      Eigen::Vector3d::Zero(), c.p_shoulder, c.p_elbow, c.p_wc, c.p_wc, c.p_wc};
  Jacobian6 J;
  for (int j = 0; j < 6; ++j) {
    const Eigen::Vector3d lever_m = (c.p_flange - points[j]) * 1e-3;
    J.block<3, 1>(0, j) = axes[j].cross(lever_m);
    J.block<3, 1>(3, j) = axes[j];
  }
  return J;
}

SingularityMeasure irb140Singularity(const JointsRad& q) {
  const Eigen::JacobiSVD<Jacobian6> svd(irb140Jacobian(q));
  const auto& s = svd.singularValues();
  const double smin = s(5);
  const double cond = smin > 0.0 ? s(0) / smin : std::numeric_limits<double>::infinity();
  return {std::abs(q[4]), cond};
}

}  // namespace periscope::robotlink
