// Hand-derived reference for the elastic energy W[s, s~] = W_mem + eta * W_bend.
// See shellspace/reference.h for the API and docs/energies.md for the
// conventions. No automatic differentiation: every derivative below is an explicit
// formula, stated in the comment next to the code that implements it.
//
// Membrane route (per triangle). Everything is a function of the squared edge
// lengths a_i = |undeformed edge i|^2 and b_i = |deformed edge i|^2 (edge i is
// opposite vertex i, E_i = p_{i+2} - p_{i+1}). With the symmetric 3x3 matrix M,
// M_ii = -1, M_ij = 1 (i != j), i.e. (M v)_i = v_j + v_k - v_i, define
//     P = a^T M a = 16 A^2          (Heron; A the undeformed area)
//     Q = a^T M b = sum_i (b_j + b_k - b_i) a_i
//     R = b^T M b = 16 A~^2.
// Then tr G = 2 Q / P (= Q / (8 A^2)), det G = R / P, and A Wd(G) = f(P, Q, R).
// Derivatives go f(P, Q, R) -> (a, b) -> 18 vertex coordinates; P, Q, R are
// quadratic forms in (a, b) and a_i, b_i quadratic in the coordinates, so each inner
// map has a constant Hessian and the chain rule has the form
//     Hess = J^T (d2 outer) J + sum_u (d outer / d u) Hess(u).
//
// Bending route (per hinge (i, j, k, l)). In the edge frame e = x_j - x_i,
// a = x_k - x_i, b = x_l - x_i, with n0 = e x a and n1 = b x e:
//     n0 x n1 = -det[e, a, b] e            (vector triple product expansion), so
//     Y := (n0 x n1).e / |e| = -|e| det[e, a, b],
//     X := n0 . n1 = (e.a)(e.b) - |e|^2 (a.b)   (Binet-Cauchy),
//     theta = atan2(Y, X),
// and the weight w = 3 |e|^2 / (A_0 + A_1), A_0 = |e x a| / 2, A_1 = |e x b| / 2.
// Derivatives are taken in the 9 frame variables (e, a, b) and mapped to the 12
// vertex coordinates by the constant linear map L: (x_i, x_j, x_k, x_l) -> (e, a, b),
// i.e. grad_x = L^T grad_frame and Hess_x = L^T Hess_frame L.
#include "shellspace/reference.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace shellspace {
namespace reference {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector9d = Eigen::Matrix<double, 9, 1>;
using Matrix9d = Eigen::Matrix<double, 9, 9>;
using Vector12d = Eigen::Matrix<double, 12, 1>;
using Matrix12d = Eigen::Matrix<double, 12, 12>;
using Triplets = std::vector<Eigen::Triplet<double>>;

constexpr double kPi = 3.14159265358979323846;

// How much of an element to evaluate.
enum class Order { kValue = 0, kGradient = 1, kHessian = 2 };

bool Wants(Order order, Order level) { return static_cast<int>(order) >= static_cast<int>(level); }

// [v]_x, the matrix with [v]_x u = v x u.
Matrix3d CrossMatrix(const Vector3d& v) {
  Matrix3d m;
  m << 0.0, -v.z(), v.y(),  //
      v.z(), 0.0, -v.x(),   //
      -v.y(), v.x(), 0.0;
  return m;
}

// d = theta - theta~ wrapped into (-pi, pi]; the input lies in [-2 pi, 2 pi].
double WrapAngle(double d) {
  if (d > kPi) return d - 2.0 * kPi;
  if (d <= -kPi) return d + 2.0 * kPi;
  return d;
}

// ---------------------------------------------------------------------------------
// Membrane term.

// (M v)_i = v_j + v_k - v_i.
Vector3d ApplyM(const Vector3d& v) { return Vector3d::Constant(v.sum()) - 2.0 * v; }

Matrix3d MatrixM() { return Matrix3d::Ones() - 2.0 * Matrix3d::Identity(); }

// Edge vectors E_i = p_{i+2} - p_{i+1} of a triangle, their squared lengths, and
// 16 A^2 = 4 |E_1 x E_2|^2 (equal to a^T M a; the cross product keeps it >= 0 and
// accurate for thin triangles, where Heron's formula cancels).
struct TriangleEdges {
  Vector3d edge[3];
  Vector3d squared_length;
  double sixteen_area_squared;
};

TriangleEdges MakeTriangleEdges(const Vector3d p[3]) {
  TriangleEdges t;
  for (int i = 0; i < 3; ++i) {
    t.edge[i] = p[(i + 2) % 3] - p[(i + 1) % 3];
    t.squared_length(i) = t.edge[i].squaredNorm();
  }
  t.sixteen_area_squared = 4.0 * t.edge[1].cross(t.edge[2]).squaredNorm();
  return t;
}

// f(P, Q, R) = A Wd(G) with A = sqrt(P) / 4, tr G = 2 Q / P, det G = R / P, and its
// first and second partial derivatives (f_QQ = f_QR = 0).
struct MembranePartials {
  double value;
  double p, q, r;         // f_P, f_Q, f_R
  double pp, pq, pr, rr;  // f_PP, f_PQ, f_PR, f_RR
};

MembranePartials MembraneFunction(double P, double Q, double R, double mu, double lambda, Order order) {
  MembranePartials f;
  // Wd(G) = mu/2 tr G + lambda/4 det G - c log det G - c1, evaluated directly.
  const double c = 0.5 * mu + 0.25 * lambda;
  const double c1 = mu + 0.25 * lambda;
  const double trace = 2.0 * Q / P;
  const double det = R / P;
  const double area = 0.25 * std::sqrt(P);
  f.value = area * (0.5 * mu * trace + 0.25 * lambda * det - c * std::log(det) - c1);
  if (!Wants(order, Order::kGradient)) return f;
  // Written as f = 1/4 [T P^{-1/2} + P^{1/2} L] with T = mu Q + lambda/4 R and
  // L = c log(P / R) - c1:
  //   f_P  = 1/4 P^{-1/2} (-T / (2P) + L / 2 + c)
  //   f_Q  = 1/4 mu P^{-1/2}
  //   f_R  = 1/4 (lambda/4 P^{-1/2} - c P^{1/2} / R)
  //   f_PP = 1/16 P^{-3/2} (3 T / P - L)
  //   f_PQ = -1/8 mu P^{-3/2}
  //   f_PR = -1/4 (lambda/8 P^{-3/2} + c / (2R) P^{-1/2})
  //   f_RR = 1/4 c P^{1/2} / R^2
  const double T = mu * Q + 0.25 * lambda * R;
  const double L = c * std::log(P / R) - c1;
  const double sqrt_p = std::sqrt(P);
  const double inv_sqrt_p = 1.0 / sqrt_p;
  const double inv_p32 = inv_sqrt_p / P;
  f.p = 0.25 * inv_sqrt_p * (-0.5 * T / P + 0.5 * L + c);
  f.q = 0.25 * mu * inv_sqrt_p;
  f.r = 0.25 * (0.25 * lambda * inv_sqrt_p - c * sqrt_p / R);
  if (!Wants(order, Order::kHessian)) return f;
  f.pp = inv_p32 * (3.0 * T / P - L) / 16.0;
  f.pq = -0.125 * mu * inv_p32;
  f.pr = -0.25 * (0.125 * lambda * inv_p32 + 0.5 * c * inv_sqrt_p / R);
  f.rr = 0.25 * c * sqrt_p / (R * R);
  return f;
}

// Jacobian J^T (18 x 6) of (a_0, a_1, a_2, b_0, b_1, b_2) with respect to the
// coordinates (x_0, x_1, x_2, y_0, y_1, y_2): a_i = |x_k - x_j|^2 (j = i+1, k = i+2)
// has d a_i / d x_k = 2 E_i and d a_i / d x_j = -2 E_i; b_i likewise in y.
Eigen::Matrix<double, 18, 6> SquaredLengthJacobianTransposed(const TriangleEdges& ex, const TriangleEdges& ey) {
  Eigen::Matrix<double, 18, 6> jt = Eigen::Matrix<double, 18, 6>::Zero();
  for (int shape = 0; shape < 2; ++shape) {
    const TriangleEdges& t = shape == 0 ? ex : ey;
    for (int i = 0; i < 3; ++i) {
      const int j = (i + 1) % 3, k = (i + 2) % 3;
      jt.block<3, 1>(9 * shape + 3 * k, 3 * shape + i) = 2.0 * t.edge[i];
      jt.block<3, 1>(9 * shape + 3 * j, 3 * shape + i) = -2.0 * t.edge[i];
    }
  }
  return jt;
}

// Adds sum_u c_u Hess(u) over the six squared lengths u = a_i, b_i, with
// Hess(|p_k - p_j|^2) = 2 [[I, -I], [-I, I]] on the vertex blocks (j, k).
void AddSquaredLengthHessians(const Vector6d& c, bool x, bool y, MembraneElement* out) {
  for (int shape = 0; shape < 2; ++shape) {
    if (!(shape == 0 ? x : y)) continue;
    for (int i = 0; i < 3; ++i) {
      const int j = 9 * shape + 3 * ((i + 1) % 3), k = 9 * shape + 3 * ((i + 2) % 3);
      const double s = 2.0 * c(3 * shape + i);
      for (int d = 0; d < 3; ++d) {
        out->hessian(j + d, j + d) += s;
        out->hessian(k + d, k + d) += s;
        out->hessian(j + d, k + d) -= s;
        out->hessian(k + d, j + d) -= s;
      }
    }
  }
}

void EvaluateMembrane(const Vector3d x[3], const Vector3d y[3], double mu, double lambda, Order order,
                      ElementVariables variables, MembraneElement* out) {
  const bool want_x = variables != ElementVariables::kDeformed;
  const bool want_y = variables != ElementVariables::kUndeformed;
  const TriangleEdges ex = MakeTriangleEdges(x);
  const TriangleEdges ey = MakeTriangleEdges(y);
  const Vector3d& a = ex.squared_length;
  const Vector3d& b = ey.squared_length;
  const Vector3d ma = ApplyM(a), mb = ApplyM(b);
  // P = a^T M a and R = b^T M b from the cross product (see MakeTriangleEdges);
  // Q = a^T M b.
  const double P = ex.sixteen_area_squared, R = ey.sixteen_area_squared, Q = a.dot(mb);
  const MembranePartials f = MembraneFunction(P, Q, R, mu, lambda, order);
  out->energy = f.value;
  if (!Wants(order, Order::kGradient)) return;

  // Gradient in (a, b), with dP/da = 2 Ma, dQ/da = Mb, dQ/db = Ma, dR/db = 2 Mb:
  //   df/da = 2 f_P Ma + f_Q Mb,   df/db = f_Q Ma + 2 f_R Mb.
  Vector6d grad_ab;
  grad_ab.head<3>() = 2.0 * f.p * ma + f.q * mb;
  grad_ab.tail<3>() = f.q * ma + 2.0 * f.r * mb;
  // J^T is block diagonal: the x coordinates move only a, the y coordinates only b.
  const Eigen::Matrix<double, 18, 6> jt = SquaredLengthJacobianTransposed(ex, ey);
  const auto jt_a = jt.topLeftCorner<9, 3>();
  const auto jt_b = jt.bottomRightCorner<9, 3>();
  if (want_x) out->gradient.head<9>().noalias() = jt_a * grad_ab.head<3>();
  else out->gradient.head<9>().setZero();
  if (want_y) out->gradient.tail<9>().noalias() = jt_b * grad_ab.tail<3>();
  else out->gradient.tail<9>().setZero();
  if (!Wants(order, Order::kHessian)) return;
  if (!(want_x && want_y)) out->hessian.setZero();

  // Hessian in (a, b), with the constant Hessians d2P/da2 = 2M, d2Q/dadb = M,
  // d2R/db2 = 2M and f_QQ = f_QR = 0:
  //   d2f/da2  = 4 f_PP Ma Ma^T + 2 f_PQ (Ma Mb^T + Mb Ma^T) + 2 f_P M
  //   d2f/dadb = 2 Ma (f_PQ Ma + 2 f_PR Mb)^T + f_Q M
  //   d2f/db2  = 4 f_RR Mb Mb^T + 2 f_R M
  // Coordinates: H = J^T (d2f) J + sum_i (df/da_i) Hess(a_i) + sum_i (df/db_i) Hess(b_i),
  // block by block. (Coefficient-based products: these fixed sizes are too small for
  // Eigen's GEMM.)
  const Matrix3d m = MatrixM();
  if (want_x) {
    const Matrix3d h_aa =
        4.0 * f.pp * ma * ma.transpose() + 2.0 * f.pq * (ma * mb.transpose() + mb * ma.transpose()) + 2.0 * f.p * m;
    const Eigen::Matrix<double, 9, 3> left = jt_a.lazyProduct(h_aa);
    out->hessian.topLeftCorner<9, 9>().noalias() = left.lazyProduct(jt_a.transpose());
  }
  if (want_x && want_y) {
    const Matrix3d h_ab = 2.0 * ma * (f.pq * ma + 2.0 * f.pr * mb).transpose() + f.q * m;
    const Eigen::Matrix<double, 9, 3> left = jt_a.lazyProduct(h_ab);
    out->hessian.topRightCorner<9, 9>().noalias() = left.lazyProduct(jt_b.transpose());
    out->hessian.bottomLeftCorner<9, 9>() = out->hessian.topRightCorner<9, 9>().transpose();
  }
  if (want_y) {
    const Matrix3d h_bb = 4.0 * f.rr * mb * mb.transpose() + 2.0 * f.r * m;
    const Eigen::Matrix<double, 9, 3> left = jt_b.lazyProduct(h_bb);
    out->hessian.bottomRightCorner<9, 9>().noalias() = left.lazyProduct(jt_b.transpose());
  }
  AddSquaredLengthHessians(grad_ab, want_x, want_y, out);
}

// ---------------------------------------------------------------------------------
// Bending term. Frame vectors are ordered (e, a, b) in 9-vectors.

struct HingeFrame {
  Vector3d e, a, b;
};

HingeFrame MakeHingeFrame(const Vector3d p[4]) { return {p[1] - p[0], p[2] - p[0], p[3] - p[0]}; }

// A scalar of the frame with its gradient and Hessian in (e, a, b).
struct FrameScalar {
  double value;
  Vector9d gradient;
  Matrix9d hessian;
};

// X = n0 . n1 = (e.a)(e.b) - (e.e)(a.b):
//   dX/de = a (e.b) + b (e.a) - 2 e (a.b),  dX/da = e (e.b) - b (e.e),
//   dX/db = e (e.a) - a (e.e);
//   d2X/de2 = a b^T + b a^T - 2 (a.b) I,  d2X/deda = (e.b) I + b e^T - 2 e b^T,
//   d2X/dedb = (e.a) I + a e^T - 2 e a^T,  d2X/dadb = e e^T - (e.e) I,
//   d2X/da2 = d2X/db2 = 0.
void CosineTerm(const HingeFrame& h, Order order, FrameScalar* x) {
  const Vector3d &e = h.e, &a = h.a, &b = h.b;
  const double ea = e.dot(a), eb = e.dot(b), ee = e.dot(e), ab = a.dot(b);
  x->value = ea * eb - ee * ab;
  if (!Wants(order, Order::kGradient)) return;
  x->gradient << a * eb + b * ea - 2.0 * ab * e, e * eb - ee * b, e * ea - ee * a;
  if (!Wants(order, Order::kHessian)) return;
  const Matrix3d id = Matrix3d::Identity();
  Matrix9d& hx = x->hessian;
  hx.block<3, 3>(0, 0) = a * b.transpose() + b * a.transpose() - 2.0 * ab * id;
  hx.block<3, 3>(0, 3) = eb * id + b * e.transpose() - 2.0 * e * b.transpose();
  hx.block<3, 3>(0, 6) = ea * id + a * e.transpose() - 2.0 * e * a.transpose();
  hx.block<3, 3>(3, 3).setZero();
  hx.block<3, 3>(3, 6) = e * e.transpose() - ee * id;
  hx.block<3, 3>(6, 6).setZero();
  hx.block<3, 3>(3, 0) = hx.block<3, 3>(0, 3).transpose();
  hx.block<3, 3>(6, 0) = hx.block<3, 3>(0, 6).transpose();
  hx.block<3, 3>(6, 3) = hx.block<3, 3>(3, 6).transpose();
}

// Y = (n0 x n1).e / |e| = -l D with l = |e| and D = det[e, a, b] = e.(a x b):
//   dD = (a x b, b x e, e x a);  d2D/deda = -[b]_x, d2D/dedb = [a]_x,
//   d2D/dadb = -[e]_x, diagonal blocks 0;
//   dl = (e / l, 0, 0);  d2l/de2 = (I - e e^T / l^2) / l;
//   dY = -(D dl + l dD),  d2Y = -(D d2l + dl dD^T + dD dl^T + l d2D).
void SineTerm(const HingeFrame& h, Order order, FrameScalar* y) {
  const Vector3d &e = h.e, &a = h.a, &b = h.b;
  const double l = e.norm();
  const double D = e.dot(a.cross(b));
  y->value = -l * D;
  if (!Wants(order, Order::kGradient)) return;
  Vector9d dd;
  dd << a.cross(b), b.cross(e), e.cross(a);
  const Vector3d unit_e = e / l;
  y->gradient = -l * dd;
  y->gradient.head<3>() -= D * unit_e;
  if (!Wants(order, Order::kHessian)) return;
  Matrix9d& hy = y->hessian;
  hy.setZero();
  hy.block<3, 3>(0, 3) = l * CrossMatrix(b);   // -l d2D/deda
  hy.block<3, 3>(0, 6) = -l * CrossMatrix(a);  // -l d2D/dedb
  hy.block<3, 3>(3, 6) = l * CrossMatrix(e);   // -l d2D/dadb
  hy.block<3, 3>(3, 0) = hy.block<3, 3>(0, 3).transpose();
  hy.block<3, 3>(6, 0) = hy.block<3, 3>(0, 6).transpose();
  hy.block<3, 3>(6, 3) = hy.block<3, 3>(3, 6).transpose();
  // -(dl dD^T + dD dl^T): nonzero in the e rows and the e columns.
  hy.topRows<3>() -= unit_e * dd.transpose();
  hy.leftCols<3>() -= dd * unit_e.transpose();
  // -D d2l.
  hy.block<3, 3>(0, 0) -= (D / l) * (Matrix3d::Identity() - unit_e * unit_e.transpose());
}

// theta = atan2(Y, X), r2 = X^2 + Y^2 (= |n0|^2 |n1|^2):
//   theta_X = -Y / r2, theta_Y = X / r2,
//   theta_XX = 2XY / r2^2 = -theta_YY, theta_XY = (Y^2 - X^2) / r2^2;
//   d theta = theta_X dX + theta_Y dY,
//   d2 theta = theta_XX (dX dX^T - dY dY^T) + theta_XY (dX dY^T + dY dX^T)
//              + theta_X d2X + theta_Y d2Y.
void AngleInFrame(const HingeFrame& h, Order order, FrameScalar* theta) {
  FrameScalar x, y;
  CosineTerm(h, order, &x);
  SineTerm(h, order, &y);
  theta->value = std::atan2(y.value, x.value);
  if (!Wants(order, Order::kGradient)) return;
  const double r2 = x.value * x.value + y.value * y.value;
  const double t_x = -y.value / r2, t_y = x.value / r2;
  theta->gradient = t_x * x.gradient + t_y * y.gradient;
  if (!Wants(order, Order::kHessian)) return;
  const double t_xx = 2.0 * x.value * y.value / (r2 * r2);
  const double t_xy = (y.value * y.value - x.value * x.value) / (r2 * r2);
  const Matrix9d xy = x.gradient * y.gradient.transpose();
  theta->hessian = t_xx * (x.gradient * x.gradient.transpose() - y.gradient * y.gradient.transpose()) +
                   t_xy * (xy + xy.transpose()) + t_x * x.hessian + t_y * y.hessian;
}

// Gram determinant Gamma(u, v) = |u|^2 |v|^2 - (u.v)^2 = |u x v|^2 in (u, v):
//   dGamma/du = 2 u (v.v) - 2 v (u.v),  dGamma/dv = 2 v (u.u) - 2 u (u.v),
//   d2Gamma/du2 = 2 (v.v) I - 2 v v^T,  d2Gamma/dv2 = 2 (u.u) I - 2 u u^T,
//   d2Gamma/dudv = 4 u v^T - 2 v u^T - 2 (u.v) I.
// The triangle area sqrt(Gamma) / 2 then has
//   dA = dGamma / (4 sqrt(Gamma)),  d2A = d2Gamma / (4 sqrt(Gamma)) - dGamma dGamma^T / (8 Gamma^{3/2}).
// Adds A and its derivatives to `area`, with u = e and v the frame vector at
// `v_offset` (3 for a, 6 for b).
void AddTriangleArea(const Vector3d& u, const Vector3d& v, int v_offset, Order order, FrameScalar* area) {
  const double gamma = u.cross(v).squaredNorm();
  const double root = std::sqrt(gamma);
  area->value += 0.5 * root;
  if (!Wants(order, Order::kGradient)) return;
  const double uu = u.dot(u), vv = v.dot(v), uv = u.dot(v);
  Vector6d dg;
  dg << 2.0 * vv * u - 2.0 * uv * v, 2.0 * uu * v - 2.0 * uv * u;
  area->gradient.head<3>() += dg.head<3>() / (4.0 * root);
  area->gradient.segment<3>(v_offset) += dg.tail<3>() / (4.0 * root);
  if (!Wants(order, Order::kHessian)) return;
  const Matrix3d id = Matrix3d::Identity();
  Matrix6d hg;
  hg.topLeftCorner<3, 3>() = 2.0 * vv * id - 2.0 * v * v.transpose();
  hg.bottomRightCorner<3, 3>() = 2.0 * uu * id - 2.0 * u * u.transpose();
  hg.topRightCorner<3, 3>() = 4.0 * u * v.transpose() - 2.0 * v * u.transpose() - 2.0 * uv * id;
  hg.bottomLeftCorner<3, 3>() = hg.topRightCorner<3, 3>().transpose();
  const Matrix6d ha = hg / (4.0 * root) - dg * dg.transpose() / (8.0 * gamma * root);
  area->hessian.block<3, 3>(0, 0) += ha.topLeftCorner<3, 3>();
  area->hessian.block<3, 3>(0, v_offset) += ha.topRightCorner<3, 3>();
  area->hessian.block<3, 3>(v_offset, 0) += ha.bottomLeftCorner<3, 3>();
  area->hessian.block<3, 3>(v_offset, v_offset) += ha.bottomRightCorner<3, 3>();
}

// w = 3 q / S with q = |e|^2 and S = A_0 + A_1:
//   dw = 3 (dq / S - q dS / S^2),
//   d2w = 3 (d2q / S - (dq dS^T + dS dq^T) / S^2 + 2 q dS dS^T / S^3 - q d2S / S^2),
// dq = (2e, 0, 0), d2q = 2I on the (e, e) block.
void HingeWeightInFrame(const HingeFrame& h, Order order, FrameScalar* w) {
  FrameScalar s;
  s.value = 0.0;
  if (Wants(order, Order::kGradient)) s.gradient.setZero();
  if (Wants(order, Order::kHessian)) s.hessian.setZero();
  AddTriangleArea(h.e, h.a, 3, order, &s);
  AddTriangleArea(h.e, h.b, 6, order, &s);
  const double q = h.e.squaredNorm();
  w->value = 3.0 * q / s.value;
  if (!Wants(order, Order::kGradient)) return;
  Vector9d dq = Vector9d::Zero();
  dq.head<3>() = 2.0 * h.e;
  w->gradient = 3.0 * (dq / s.value - (q / (s.value * s.value)) * s.gradient);
  if (!Wants(order, Order::kHessian)) return;
  const double s2 = s.value * s.value;
  const Matrix9d cross = dq * s.gradient.transpose();
  w->hessian = 3.0 * (-(cross + cross.transpose()) / s2 +
                      (2.0 * q / (s2 * s.value)) * s.gradient * s.gradient.transpose() - (q / s2) * s.hessian);
  w->hessian.block<3, 3>(0, 0).diagonal().array() += 6.0 / s.value;
}

// L^T m for a 9 x N matrix m: rows (e, a, b) -> rows (x_i, x_j, x_k, x_l), using
// e = x_j - x_i, a = x_k - x_i, b = x_l - x_i: the x_j, x_k, x_l rows are the e, a, b
// rows and the x_i row is minus their sum.
template <int N>
Eigen::Matrix<double, 12, N> FrameToVertices(const Eigen::Matrix<double, 9, N>& m) {
  Eigen::Matrix<double, 12, N> out;
  out.template bottomRows<9>() = m;
  out.template topRows<3>() =
      -(m.template topRows<3>() + m.template middleRows<3>(3) + m.template bottomRows<3>());
  return out;
}

// L^T H L for a symmetric 9 x 9 H (the transpose of L^T H is H L).
Matrix12d FrameToVerticesHessian(const Matrix9d& h) {
  const Eigen::Matrix<double, 12, 9> lth = FrameToVertices<9>(h);
  return FrameToVertices<12>(lth.transpose());
}

// A scalar of the hinge vertices with gradient and Hessian in (x_i, x_j, x_k, x_l).
struct VertexScalar {
  double value;
  Vector12d gradient;
  Matrix12d hessian;
};

VertexScalar ToVertices(const FrameScalar& s, Order order) {
  VertexScalar v;
  v.value = s.value;
  if (Wants(order, Order::kGradient)) v.gradient = FrameToVertices<1>(s.gradient);
  if (Wants(order, Order::kHessian)) v.hessian = FrameToVerticesHessian(s.hessian);
  return v;
}

void EvaluateHinge(const Vector3d x[4], const Vector3d y[4], Order order, ElementVariables variables,
                   HingeElement* out) {
  const bool want_x = variables != ElementVariables::kDeformed;
  const bool want_y = variables != ElementVariables::kUndeformed;
  // theta(x) and w(x) enter y's derivatives by value only, theta(y) x's.
  const Order order_x = want_x ? order : Order::kValue, order_y = want_y ? order : Order::kValue;
  const HingeFrame fx = MakeHingeFrame(x), fy = MakeHingeFrame(y);
  FrameScalar frame_theta_x, frame_theta_y, frame_w;
  AngleInFrame(fx, order_x, &frame_theta_x);
  AngleInFrame(fy, order_y, &frame_theta_y);
  HingeWeightInFrame(fx, order_x, &frame_w);
  const VertexScalar tx = ToVertices(frame_theta_x, order_x);
  const VertexScalar ty = ToVertices(frame_theta_y, order_y);
  const VertexScalar w = ToVertices(frame_w, order_x);
  // E = w(x) d^2 with d = wrap(theta(x) - theta(y)); d d/dx = g_x, d d/dy = -g_y.
  const double d = WrapAngle(tx.value - ty.value);
  out->energy = w.value * d * d;
  if (!Wants(order, Order::kGradient)) return;
  // grad_x = d^2 grad w + 2 w d g_x,  grad_y = -2 w d g_y.
  if (want_x) out->gradient.head<12>() = d * d * w.gradient + 2.0 * w.value * d * tx.gradient;
  else out->gradient.head<12>().setZero();
  if (want_y) out->gradient.tail<12>() = -2.0 * w.value * d * ty.gradient;
  else out->gradient.tail<12>().setZero();
  if (!Wants(order, Order::kHessian)) return;
  if (!(want_x && want_y)) out->hessian.setZero();
  // H_xx = d^2 Hess w + 2 d (grad w g_x^T + g_x grad w^T) + 2 w (g_x g_x^T + d Hess theta(x))
  // H_yy = 2 w (g_y g_y^T - d Hess theta(y))
  // H_xy = -2 d grad w g_y^T - 2 w g_x g_y^T
  if (want_x) {
    const Matrix12d wx = w.gradient * tx.gradient.transpose();
    out->hessian.topLeftCorner<12, 12>() = d * d * w.hessian + 2.0 * d * (wx + wx.transpose()) +
                                           2.0 * w.value * (tx.gradient * tx.gradient.transpose() + d * tx.hessian);
  }
  if (want_y)
    out->hessian.bottomRightCorner<12, 12>() =
        2.0 * w.value * (ty.gradient * ty.gradient.transpose() - d * ty.hessian);
  if (want_x && want_y) {
    out->hessian.topRightCorner<12, 12>() =
        -2.0 * (d * w.gradient + w.value * tx.gradient) * ty.gradient.transpose();
    out->hessian.bottomLeftCorner<12, 12>() = out->hessian.topRightCorner<12, 12>().transpose();
  }
}

// ---------------------------------------------------------------------------------
// Assembly.

struct TripletLists {
  Triplets undeformed, deformed, mixed;
};

// Adds `scale` times an element with kN vertices (gradient 6kN, Hessian 6kN x 6kN,
// undeformed unknowns first) to the global result. Diagonal blocks: only the upper
// triangle (global row <= global column) is emitted and mirrored after assembly
// (SymmetricFromUpperTriplets), which halves their triplets and makes the assembled
// matrices exactly symmetric.
template <int kN, typename Element>
void Scatter(const std::array<int, kN>& vertices, double scale, const Element& element, const Selection& selection,
             Derivatives* out, TripletLists* triplets) {
  constexpr int kLocal = 3 * kN;
  std::array<int, kLocal> global;
  for (int p = 0; p < kLocal; ++p) global[p] = 3 * vertices[p / 3] + p % 3;
  if (selection.gradients) {
    for (int p = 0; p < kLocal; ++p) {
      out->grad_undeformed(global[p]) += scale * element.gradient(p);
      out->grad_deformed(global[p]) += scale * element.gradient(kLocal + p);
    }
  }
  if (!selection.hessians) return;
  for (int q = 0; q < kLocal; ++q) {
    for (int p = 0; p <= q; ++p) {
      const int row = std::min(global[p], global[q]), col = std::max(global[p], global[q]);
      triplets->undeformed.emplace_back(row, col, scale * element.hessian(p, q));
      triplets->deformed.emplace_back(row, col, scale * element.hessian(kLocal + p, kLocal + q));
    }
    for (int p = 0; p < kLocal; ++p) {
      triplets->mixed.emplace_back(global[p], global[q], scale * element.hessian(p, kLocal + q));
    }
  }
}

void CheckInput(const Topology& topology, const Positions& undeformed, const Positions& deformed) {
  const int m = topology.num_vertices;
  auto check_shape = [m](const Positions& s, const char* name) {
    if (s.rows() != m) {
      throw Error(std::string("reference::ElasticEnergyDerivatives: ") + name + " shape has " +
                  std::to_string(s.rows()) + " vertices, topology has " + std::to_string(m));
    }
  };
  check_shape(undeformed, "undeformed");
  check_shape(deformed, "deformed");
  auto in_range = [m](int v) { return v >= 0 && v < m; };
  for (Eigen::Index f = 0; f < topology.faces.rows(); ++f) {
    if (!in_range(topology.faces(f, 0)) || !in_range(topology.faces(f, 1)) || !in_range(topology.faces(f, 2))) {
      throw Error("reference::ElasticEnergyDerivatives: face " + std::to_string(f) +
                  " has a vertex index out of range");
    }
  }
  for (size_t h = 0; h < topology.hinges.size(); ++h) {
    const Hinge& g = topology.hinges[h];
    if (!in_range(g.i) || !in_range(g.j) || !in_range(g.k) || !in_range(g.l)) {
      throw Error("reference::ElasticEnergyDerivatives: hinge " + std::to_string(h) +
                  " has a vertex index out of range");
    }
  }
}

Eigen::SparseMatrix<double> FromTriplets(int n, const Triplets& triplets) {
  Eigen::SparseMatrix<double> matrix(n, n);
  matrix.setFromTriplets(triplets.begin(), triplets.end());
  return matrix;
}

// The full symmetric matrix whose upper triangle the triplets give.
Eigen::SparseMatrix<double> SymmetricFromUpperTriplets(int n, const Triplets& upper_triplets) {
  const Eigen::SparseMatrix<double> upper = FromTriplets(n, upper_triplets);
  Eigen::SparseMatrix<double> full = upper.selfadjointView<Eigen::Upper>();
  return full;
}

Vector3d Row(const Positions& s, int v) { return s.row(v).transpose(); }

}  // namespace

MembraneElement MembraneTriangle(const Eigen::Vector3d x[3], const Eigen::Vector3d y[3], double mu,
                                 double lambda, ElementOrder order, ElementVariables variables) {
  MembraneElement element;
  EvaluateMembrane(x, y, mu, lambda, static_cast<Order>(order), variables, &element);
  return element;
}

HingeElement HingeBending(const Eigen::Vector3d x[4], const Eigen::Vector3d y[4], ElementOrder order,
                          ElementVariables variables) {
  HingeElement element;
  EvaluateHinge(x, y, static_cast<Order>(order), variables, &element);
  return element;
}

double DihedralAngle(const Eigen::Vector3d& xi, const Eigen::Vector3d& xj, const Eigen::Vector3d& xk,
                     const Eigen::Vector3d& xl) {
  const Vector3d p[4] = {xi, xj, xk, xl};
  FrameScalar theta;
  AngleInFrame(MakeHingeFrame(p), Order::kValue, &theta);
  // atan2 returns -pi for (Y, X) = (-0, X < 0); report it as pi.
  return theta.value == -kPi ? kPi : theta.value;
}

Derivatives ElasticEnergyDerivatives(const Topology& topology, const Positions& undeformed,
                                     const Positions& deformed, const Material& material,
                                     const Selection& selection) {
  material.Validate();
  CheckInput(topology, undeformed, deformed);
  const int n = 3 * topology.num_vertices;
  const Order order = selection.hessians    ? Order::kHessian
                      : selection.gradients ? Order::kGradient
                                            : Order::kValue;
  Derivatives out;
  if (selection.gradients) {
    out.grad_undeformed = Eigen::VectorXd::Zero(n);
    out.grad_deformed = Eigen::VectorXd::Zero(n);
  }
  TripletLists triplets;
  if (selection.hessians) {
    // Per element with N local unknowns: N^2 mixed entries, N (N + 1) / 2 upper ones.
    const size_t faces = selection.membrane ? topology.num_faces() : 0;
    const size_t hinges = selection.bending ? topology.hinges.size() : 0;
    triplets.mixed.reserve(81 * faces + 144 * hinges);
    triplets.undeformed.reserve(45 * faces + 78 * hinges);
    triplets.deformed.reserve(45 * faces + 78 * hinges);
  }

  if (selection.membrane) {
    MembraneElement element;
    for (int f = 0; f < topology.num_faces(); ++f) {
      const std::array<int, 3> v = {topology.faces(f, 0), topology.faces(f, 1), topology.faces(f, 2)};
      const Vector3d x[3] = {Row(undeformed, v[0]), Row(undeformed, v[1]), Row(undeformed, v[2])};
      const Vector3d y[3] = {Row(deformed, v[0]), Row(deformed, v[1]), Row(deformed, v[2])};
      EvaluateMembrane(x, y, material.mu, material.lambda, order, ElementVariables::kBoth, &element);
      out.membrane += element.energy;
      if (order != Order::kValue) Scatter<3>(v, 1.0, element, selection, &out, &triplets);
    }
  }

  if (selection.bending) {
    const double eta = material.bending_weight;
    HingeElement element;
    double bending = 0.0;
    for (const Hinge& h : topology.hinges) {
      const std::array<int, 4> v = {h.i, h.j, h.k, h.l};
      const Vector3d x[4] = {Row(undeformed, v[0]), Row(undeformed, v[1]), Row(undeformed, v[2]),
                             Row(undeformed, v[3])};
      const Vector3d y[4] = {Row(deformed, v[0]), Row(deformed, v[1]), Row(deformed, v[2]), Row(deformed, v[3])};
      EvaluateHinge(x, y, order, ElementVariables::kBoth, &element);
      bending += element.energy;
      if (order != Order::kValue) Scatter<4>(v, eta, element, selection, &out, &triplets);
    }
    out.bending = eta * bending;
  }

  out.total = out.membrane + out.bending;
  if (selection.hessians) {
    out.hess_undeformed = SymmetricFromUpperTriplets(n, triplets.undeformed);
    out.hess_deformed = SymmetricFromUpperTriplets(n, triplets.deformed);
    out.hess_mixed = FromTriplets(n, triplets.mixed);
  }
  return out;
}

}  // namespace reference
}  // namespace shellspace
