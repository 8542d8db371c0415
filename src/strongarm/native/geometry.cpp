// strongarm's batched geometry queries: forward kinematics, object placements, coal distances
// and collision tests over many postures and object pairs in one call from Python.
//
// Built on first use by strongarm._native (g++ against the headers and libraries of the
// installed `pin`, `coal` and `eigenpy` wheels) and cached; see that module. The objects and
// shapes are those of Pinocchio GeometryModels built in Python (their coal shapes are shared,
// not copied): layer 0 holds what is measured first (primitives, convex hulls), layer 1 the
// exact shapes (a non-convex mesh itself). Every loop checks for Ctrl-C every few hundred
// queries, so that a long batch still stops within milliseconds.
#include <pinocchio/multibody.hpp>
#include <pinocchio/geometry.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/geometry.hpp>

#include <coal/collision.h>
#include <coal/distance.h>

#include <boost/python.hpp>
#include <eigenpy/eigenpy.hpp>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace bp = boost::python;
using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using Eigen::VectorXi;
using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using RowRef = Eigen::Ref<const RowMat>;
using pinocchio::GeometryModel;
using pinocchio::Model;

namespace {

constexpr int kSignalEvery = 256;  // queries between two looks for Ctrl-C

void check_signals(Index i) {
  if (i % kSignalEvery == 0 && PyErr_CheckSignals() != 0) bp::throw_error_already_set();
}

coal::Transform3s transform_of(const RowRef& P, Index k, Index o) {
  // P row k holds every object's placement as 12 numbers: R (row-major), then t
  const double* r = P.data() + k * P.outerStride() + o * 12;
  coal::Matrix3s R;
  R << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
  return coal::Transform3s(R, coal::Vec3s(r[9], r[10], r[11]));
}

struct Batch {
  Model model;
  pinocchio::Data data;
  std::vector<GeometryModel> layers;
  Index n_obj = 0;
  std::vector<std::vector<coal::AABB>> local_box;  // per layer, per object (object frame)
  // per object: bounding sphere (object frame; radius inf: none), and a box's half sides
  // (zero where the object is no box): cheaper cuts than the world boxes in first_collision
  std::vector<coal::Vec3s> sphere_c;
  std::vector<double> sphere_r;
  std::vector<coal::Vec3s> box_half;

  Batch(const Model& m, bp::list geometry_models) : model(m), data(m) {
    const auto n = bp::len(geometry_models);
    if (n < 1) throw std::invalid_argument("Batch: at least one geometry model is needed");
    for (bp::ssize_t i = 0; i < n; ++i) {
      GeometryModel gm = bp::extract<const GeometryModel&>(geometry_models[i]);
      if (i > 0 && static_cast<Index>(gm.ngeoms) != n_obj)
        throw std::invalid_argument("Batch: the geometry models must hold the same objects");
      n_obj = static_cast<Index>(gm.ngeoms);
      std::vector<coal::AABB> boxes;
      for (const auto& obj : gm.geometryObjects) {
        obj.geometry->computeLocalAABB();
        boxes.push_back(obj.geometry->aabb_local);
      }
      local_box.push_back(boxes);
      layers.push_back(gm);
    }
    const auto n_o = static_cast<std::size_t>(n_obj);
    sphere_c.assign(n_o, coal::Vec3s::Zero());
    sphere_r.assign(n_o, std::numeric_limits<double>::infinity());
    box_half.assign(n_o, coal::Vec3s::Zero());
    for (std::size_t o = 0; o < n_o; ++o) {
      const auto* bx = dynamic_cast<const coal::Box*>(layers[0].geometryObjects[o].geometry.get());
      if (bx != nullptr) box_half[o] = bx->halfSide;
    }
  }

  // the objects' bounding spheres (object frame), from Python (strongarm's ObjectShape)
  void set_spheres(const RowRef& centres, const VectorXd& radii) {
    if (centres.rows() != n_obj || centres.cols() != 3 || radii.size() != n_obj)
      throw std::invalid_argument("Batch.set_spheres: one centre and radius per object");
    for (Index o = 0; o < n_obj; ++o) {
      sphere_c[static_cast<std::size_t>(o)] = centres.row(o).transpose();
      sphere_r[static_cast<std::size_t>(o)] = radii[o];
    }
  }

  void check_layer(int layer) const {
    if (layer < 0 || layer >= static_cast<int>(layers.size()))
      throw std::out_of_range("Batch: no such geometry layer");
  }

  void check_q(const MatrixXd& Q) const {
    if (Q.rows() != model.nq) throw std::invalid_argument("Batch: Q must have nq rows");
  }

  // world placement of every object at every posture (columns of Q): (K, n_obj * 12)
  RowMat placements(const MatrixXd& Q) {
    check_q(Q);
    const Index K = Q.cols();
    RowMat out(K, n_obj * 12);
    const GeometryModel& gm = layers[0];
    for (Index k = 0; k < K; ++k) {
      check_signals(k);
      pinocchio::forwardKinematics(model, data, Q.col(k));
      for (Index o = 0; o < n_obj; ++o) {
        const auto& obj = gm.geometryObjects[static_cast<std::size_t>(o)];
        const pinocchio::SE3 M = data.oMi[obj.parentJoint] * obj.placement;
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) out(k, o * 12 + i * 3 + j) = M.rotation()(i, j);
        for (int i = 0; i < 3; ++i) out(k, o * 12 + 9 + i) = M.translation()(i);
      }
    }
    return out;
  }

  // every joint's placement (K, njoints * 12) and, with `jacobian`, its world-aligned
  // Jacobian at its origin (K, njoints * 6 * nv, row-major per joint)
  bp::tuple joints(const MatrixXd& Q, bool jacobian) {
    check_q(Q);
    const Index K = Q.cols(), nj = model.njoints, nv = model.nv;
    MatrixXd placed(K, nj * 12);
    MatrixXd jac = jacobian ? MatrixXd::Zero(K, nj * 6 * nv) : MatrixXd(0, 0);
    pinocchio::Data::Matrix6x J(6, nv);
    for (Index k = 0; k < K; ++k) {
      check_signals(k);
      if (jacobian)
        pinocchio::computeJointJacobians(model, data, Q.col(k));
      else
        pinocchio::forwardKinematics(model, data, Q.col(k));
      for (Index j = 0; j < nj; ++j) {
        const pinocchio::SE3& M = data.oMi[static_cast<std::size_t>(j)];
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) placed(k, j * 12 + a * 3 + b) = M.rotation()(a, b);
        for (int a = 0; a < 3; ++a) placed(k, j * 12 + 9 + a) = M.translation()(a);
        if (jacobian && j > 0) {
          J.setZero();
          pinocchio::getJointJacobian(model, data, static_cast<pinocchio::JointIndex>(j),
                                      pinocchio::LOCAL_WORLD_ALIGNED, J);
          for (int r = 0; r < 6; ++r)
            for (Index c = 0; c < nv; ++c) jac(k, (j * 6 + r) * nv + c) = J(r, c);
        }
      }
    }
    return bp::make_tuple(placed, jac);
  }

  // signed distance of objects a[i] and b[i] placed as in row k[i] of P; with `witness`,
  // also (M, 9): the nearest point on a, on b (world), and the normal from a to b
  bp::tuple distances(const RowRef& P, const VectorXi& k, const VectorXi& a,
                      const VectorXi& b, int layer, bool witness, double gjk_tolerance) {
    check_layer(layer);
    const Index M = k.size();
    if (a.size() != M || b.size() != M)
      throw std::invalid_argument("Batch.distances: k, a and b must have the same length");
    if (P.cols() != n_obj * 12) throw std::invalid_argument("Batch.distances: P has the wrong width");
    const GeometryModel& gm = layers[static_cast<std::size_t>(layer)];
    VectorXd d(M);
    MatrixXd W = witness ? MatrixXd(M, 9) : MatrixXd(0, 9);
    coal::DistanceRequest req(true, true);
    req.gjk_tolerance = gjk_tolerance;
    coal::DistanceResult res;
    for (Index i = 0; i < M; ++i) {
      check_signals(i);
      if (k[i] < 0 || k[i] >= P.rows() || a[i] < 0 || a[i] >= n_obj || b[i] < 0 || b[i] >= n_obj)
        throw std::out_of_range("Batch.distances: index out of range");
      const auto& ga = gm.geometryObjects[static_cast<std::size_t>(a[i])].geometry;
      const auto& gb = gm.geometryObjects[static_cast<std::size_t>(b[i])].geometry;
      res.clear();
      d[i] = coal::distance(ga.get(), transform_of(P, k[i], a[i]), gb.get(),
                            transform_of(P, k[i], b[i]), req, res);
      if (witness) {
        W.row(i).segment<3>(0) = res.nearest_points[0];
        W.row(i).segment<3>(3) = res.nearest_points[1];
        W.row(i).segment<3>(6) = res.normal;
      }
    }
    return bp::make_tuple(d, W);
  }

  // whether objects a[i] and b[i] (row k[i] of P) are closer than margin[i]
  VectorXi collide(const RowRef& P, const VectorXi& k, const VectorXi& a, const VectorXi& b,
                   int layer, const VectorXd& margin) {
    check_layer(layer);
    const Index M = k.size();
    if (a.size() != M || b.size() != M || margin.size() != M)
      throw std::invalid_argument("Batch.collide: k, a, b and margin must have the same length");
    const GeometryModel& gm = layers[static_cast<std::size_t>(layer)];
    VectorXi hit(M);
    coal::CollisionRequest req;
    coal::CollisionResult res;
    for (Index i = 0; i < M; ++i) {
      check_signals(i);
      if (k[i] < 0 || k[i] >= P.rows() || a[i] < 0 || a[i] >= n_obj || b[i] < 0 || b[i] >= n_obj)
        throw std::out_of_range("Batch.collide: index out of range");
      req.security_margin = margin[i];
      res.clear();
      hit[i] = coal::collide(gm.geometryObjects[static_cast<std::size_t>(a[i])].geometry.get(),
                             transform_of(P, k[i], a[i]),
                             gm.geometryObjects[static_cast<std::size_t>(b[i])].geometry.get(),
                             transform_of(P, k[i], b[i]), req, res) > 0;
    }
    return hit;
  }

  // lower bounds (K, M) of the distances of objects a[i], b[i] at every row of P, without
  // coal: the larger of the bounding spheres' (centre c, radius r in the object frame;
  // r = inf: none) and the world boxes' of the objects' local boxes (half-extents e)
  RowMat cheap_bounds(const RowRef& P, const VectorXi& a, const VectorXi& b,
                      const RowRef& c, const VectorXd& r, const RowRef& box_c,
                      const RowRef& box_e) {
    const Index K = P.rows(), M = a.size();
    if (b.size() != M || c.rows() != n_obj || r.size() != n_obj || box_c.rows() != n_obj ||
        box_e.rows() != n_obj || P.cols() != n_obj * 12)
      throw std::invalid_argument("Batch.cheap_bounds: inconsistent sizes");
    const double inf = std::numeric_limits<double>::infinity();
    RowMat out(K, M);
    std::vector<Eigen::Vector3d> sc(static_cast<std::size_t>(n_obj)),
        bc(static_cast<std::size_t>(n_obj)), be(static_cast<std::size_t>(n_obj));
    for (Index k = 0; k < K; ++k) {
      check_signals(k);
      for (Index o = 0; o < n_obj; ++o) {
        const double* x = P.data() + k * P.outerStride() + o * 12;
        Eigen::Matrix3d R;
        R << x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], x[8];
        const Eigen::Vector3d t(x[9], x[10], x[11]);
        const auto so = static_cast<std::size_t>(o);
        sc[so] = R * c.row(o).transpose() + t;
        bc[so] = R * box_c.row(o).transpose() + t;
        be[so] = R.cwiseAbs() * box_e.row(o).transpose();
      }
      for (Index i = 0; i < M; ++i) {
        const auto x = static_cast<std::size_t>(a[i]), y = static_cast<std::size_t>(b[i]);
        double lb = -inf;
        if (std::isfinite(r[a[i]]) && std::isfinite(r[b[i]]))
          lb = (sc[x] - sc[y]).norm() - r[a[i]] - r[b[i]];
        const double gap = ((bc[x] - bc[y]).cwiseAbs() - be[x] - be[y]).maxCoeff();
        if (std::isfinite(gap) && gap > lb) lb = gap;
        out(k, i) = lb;
      }
    }
    return out;
  }

  // per posture (column of Q): the first pair (index into a, b) closer than thr[k], or -1.
  // Pairs whose world boxes are apart by more than thr are skipped; the others are tested
  // on layer 0, and those with exact[i] on the last layer too when layer 0 hits.
  VectorXi first_collision(const MatrixXd& Q, const VectorXi& a, const VectorXi& b,
                           const VectorXi& exact, const VectorXd& thr) {
    check_q(Q);
    const Index K = Q.cols(), M = a.size();
    if (b.size() != M || exact.size() != M || thr.size() != K)
      throw std::invalid_argument("Batch.first_collision: inconsistent lengths");
    const GeometryModel& g0 = layers.front();
    const GeometryModel& g1 = layers.back();
    const std::size_t last = layers.size() - 1;
    VectorXi out(K);
    std::vector<coal::Transform3s> tf(static_cast<std::size_t>(n_obj));
    std::vector<coal::Vec3s> centre(static_cast<std::size_t>(n_obj)), half(static_cast<std::size_t>(n_obj));
    std::vector<coal::Vec3s> ball(static_cast<std::size_t>(n_obj));
    coal::CollisionRequest req;
    coal::CollisionResult res;
    Index count = 0;
    for (Index k = 0; k < K; ++k) {
      pinocchio::forwardKinematics(model, data, Q.col(k));
      for (Index o = 0; o < n_obj; ++o) {
        const auto& obj = g0.geometryObjects[static_cast<std::size_t>(o)];
        const pinocchio::SE3 Mo = data.oMi[obj.parentJoint] * obj.placement;
        const auto so = static_cast<std::size_t>(o);
        tf[so] = coal::Transform3s(Mo.rotation(), Mo.translation());
        const coal::AABB& box = local_box[0][so];
        const coal::Vec3s c = 0.5 * (box.min_ + box.max_), e = 0.5 * (box.max_ - box.min_);
        centre[so] = Mo.rotation() * c + Mo.translation();
        half[so] = Mo.rotation().cwiseAbs() * e;
        ball[so] = Mo.rotation() * sphere_c[so] + Mo.translation();
      }
      out[k] = -1;
      for (Index i = 0; i < M; ++i) {
        check_signals(++count);
        const auto sa = static_cast<std::size_t>(a[i]), sb = static_cast<std::size_t>(b[i]);
        const coal::Vec3s gap = (centre[sa] - centre[sb]).cwiseAbs() - half[sa] - half[sb];
        if (std::isfinite(gap.maxCoeff()) && gap.maxCoeff() > thr[k]) continue;
        const double ra = sphere_r[sa], rb = sphere_r[sb];
        if (std::isfinite(ra) && std::isfinite(rb) &&
            (ball[sa] - ball[sb]).norm() - ra - rb > thr[k])
          continue;
        // a sphere against a box: the exact distance of its centre to the box, less r
        bool apart = false;
        for (int side = 0; side < 2 && !apart; ++side) {
          const auto sphere = side == 0 ? sa : sb, box = side == 0 ? sb : sa;
          if (box_half[box].isZero() || !std::isfinite(sphere_r[sphere])) continue;
          const coal::Vec3s local = tf[box].getRotation().transpose() *
                                    (ball[sphere] - tf[box].getTranslation());
          const coal::Vec3s out = (local.cwiseAbs() - box_half[box]).cwiseMax(0.0);
          apart = out.norm() - sphere_r[sphere] > thr[k];
        }
        if (apart) continue;
        req.security_margin = thr[k];
        res.clear();
        if (!coal::collide(g0.geometryObjects[sa].geometry.get(), tf[sa],
                           g0.geometryObjects[sb].geometry.get(), tf[sb], req, res))
          continue;
        if (exact[i] && last > 0) {
          res.clear();
          if (!coal::collide(g1.geometryObjects[sa].geometry.get(), tf[sa],
                             g1.geometryObjects[sb].geometry.get(), tf[sb], req, res))
            continue;
        }
        out[k] = static_cast<int>(i);
        break;
      }
    }
    return out;
  }
};

}  // namespace

BOOST_PYTHON_MODULE(strongarm_geometry) {
  eigenpy::enableEigenPy();
  eigenpy::enableEigenPySpecific<VectorXi>();
  bp::class_<Batch, boost::noncopyable>("Batch", bp::init<const Model&, bp::list>())
      .def("placements", &Batch::placements)
      .def("joints", &Batch::joints)
      .def("distances", &Batch::distances)
      .def("collide", &Batch::collide)
      .def("first_collision", &Batch::first_collision)
      .def("cheap_bounds", &Batch::cheap_bounds)
      .def("set_spheres", &Batch::set_spheres)
      .def_readonly("n_obj", &Batch::n_obj);
}
