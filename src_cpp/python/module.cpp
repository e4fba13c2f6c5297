// pybind11 module `fruitpack._core`: the C++ core as Python sees it.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <pybind11/numpy.h>

#include <limits>
#include <tuple>

#include "fruitpack/arm_collision.hpp"
#include "fruitpack/cloud_fusion.hpp"
#include "fruitpack/cloud_registration.hpp"
#include "fruitpack/gripper_collision.hpp"
#include "fruitpack/ilqr_planner.hpp"
#include "fruitpack/inverse_kinematics.hpp"
#include "fruitpack/joint_velocity_controller.hpp"
#include "fruitpack/motion_planner.hpp"
#include "fruitpack/point_sampling.hpp"
#include "fruitpack/robot_kinematics.hpp"
#include "fruitpack/workcell.hpp"

namespace py = pybind11;
using namespace fruitpack;

namespace {
Eigen::Isometry3d toIso(const Eigen::Matrix4d& m) {
  if (!m.allFinite()) throw std::invalid_argument("transform is not finite");
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = m.topLeftCorner<3, 3>();
  t.translation() = m.topRightCorner<3, 1>();
  return t;
}
Eigen::Matrix4d toMat(const Eigen::Isometry3d& t) { return t.matrix(); }

py::dict planToDict(const MotionPlan& p) {
  py::dict d;
  d["type"] = toString(p.type);
  d["feasible"] = p.feasible;
  d["reached"] = p.reached;
  d["reason"] = p.reason;
  d["keypoint_steps"] = p.keypoint_steps;
  py::list lines;
  for (const auto& l : p.lines) lines.append(py::make_tuple(l.first, l.last, toMat(l.from), toMat(l.to)));
  d["lines"] = lines;
  d["line_deviation"] = p.line_deviation;
  d["dt"] = p.dt;
  d["retimed"] = p.retimed;
  d["planned_duration"] = p.planned_duration;
  d["retime_note"] = p.retime_note;
  d["peak_velocity"] = p.peak_velocity;
  d["peak_acceleration"] = p.peak_acceleration;
  d["peak_jerk"] = p.peak_jerk;
  d["peak_tcp_acceleration"] = p.peak_tcp_acceleration;
  d["states"] = p.ilqr.states;
  d["controls"] = p.ilqr.controls;
  d["gains"] = p.ilqr.gains;
  d["position_error"] = p.ilqr.position_error;
  d["orientation_error"] = p.ilqr.orientation_error;
  d["iterations"] = p.ilqr.iterations;
  d["stop_reason"] = toString(p.ilqr.reason);
  d["cost"] = p.ilqr.cost;
  d["solve_time_ms"] = p.ilqr.solve_time_ms;
  if (p.collision)
    d["collision"] = py::make_tuple(p.collision->knot, p.collision->link, p.collision->obstacle);
  else
    d["collision"] = py::none();
  return d;
}

// A configured MotionOptions field (fruitpack::forEachConfiguredField) by name.
py::object configuredField(const MotionOptions& o, const std::string& name) {
  py::object out;
  forEachConfiguredField(o, [&](const char* field_name, const auto& field) {
    if (name == field_name) out = py::cast(field);
  });
  if (!out) throw py::key_error("no configured motion option '" + name + "'");
  return out;
}

void setConfiguredField(MotionOptions& o, const std::string& name, const py::handle& value) {
  bool found = false;
  forEachConfiguredField(o, [&](const char* field_name, auto& field) {
    if (name != field_name) return;
    found = true;
    try {
      field = value.cast<std::decay_t<decltype(field)>>();
    } catch (const py::cast_error&) {
      throw py::type_error("motion option " + name + ": a " + std::string(py::str(value.get_type().attr("__name__"))) +
                           " is not its type");
    }
  });
  if (!found) throw py::key_error("no configured motion option '" + name + "'");
}
}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "fruitpack's C++ core (kinematics from the URDF through KDL)";

  py::class_<fruitpack::RobotKinematics>(m, "RobotKinematics")
      .def(py::init<const std::string&, const std::string&, const std::string&>(), py::arg("urdf_xml"),
           py::arg("base_link") = "panda_link0", py::arg("tip_link") = "panda_hand_tcp")
      .def_static("from_file", &fruitpack::RobotKinematics::fromFile, py::arg("urdf_path"),
                  py::arg("base_link") = "panda_link0", py::arg("tip_link") = "panda_hand_tcp")
      .def_property_readonly("num_joints", &fruitpack::RobotKinematics::numJoints)
      .def_property_readonly("joint_names", &fruitpack::RobotKinematics::jointNames)
      .def_property_readonly("lower_limits", &fruitpack::RobotKinematics::lowerLimits)
      .def_property_readonly("upper_limits", &fruitpack::RobotKinematics::upperLimits)
      .def_property_readonly("velocity_limits", &fruitpack::RobotKinematics::velocityLimits)
      .def_property_readonly("base_link", &fruitpack::RobotKinematics::baseLink)
      .def_property_readonly("tip_link", &fruitpack::RobotKinematics::tipLink)
      .def(
          "forward",
          [](const fruitpack::RobotKinematics& k, const fruitpack::JointVector& q) {
            return Eigen::Matrix4d(k.forward(q).matrix());
          },
          py::arg("q"), "4x4 pose of the tip in the base frame")
      .def("jacobian", &fruitpack::RobotKinematics::jacobian, py::arg("q"),
           "6xN geometric Jacobian (linear; angular) in the base frame at the tip")
      .def("within_limits", &fruitpack::RobotKinematics::withinLimits, py::arg("q"), py::arg("margin") = 0.0)
      .def("set_tool", [](RobotKinematics& k, const Eigen::Matrix4d& m) { k.setTool(toIso(m)); }, py::arg("tool"));

  py::class_<CloudRegistrationOptions>(m, "CloudRegistrationOptions")
      .def(py::init<>())
      .def_readwrite("min_depth", &CloudRegistrationOptions::min_depth)
      .def_readwrite("median_window", &CloudRegistrationOptions::median_window)
      .def_readwrite("max_depth", &CloudRegistrationOptions::max_depth)
      .def_readwrite("voxel_size", &CloudRegistrationOptions::voxel_size)
      .def_property(
          "outlier_removal",
          [](const CloudRegistrationOptions& o) {
            return std::string(o.outlier_removal == OutlierRemoval::Radius        ? "radius"
                               : o.outlier_removal == OutlierRemoval::Statistical ? "statistical"
                                                                                  : "none");
          },
          [](CloudRegistrationOptions& o, const std::string& v) {
            if (v == "radius")
              o.outlier_removal = OutlierRemoval::Radius;
            else if (v == "statistical")
              o.outlier_removal = OutlierRemoval::Statistical;
            else if (v == "none")
              o.outlier_removal = OutlierRemoval::None;
            else
              throw std::invalid_argument("outlier_removal is radius, statistical or none");
          })
      .def_readwrite("outlier_neighbours", &CloudRegistrationOptions::outlier_neighbours)
      .def_readwrite("outlier_radius", &CloudRegistrationOptions::outlier_radius)
      .def_readwrite("outlier_std_ratio", &CloudRegistrationOptions::outlier_std_ratio);

  py::class_<CloudRegistration>(m, "CloudRegistration")
      .def(py::init<CloudRegistrationOptions>(), py::arg("options") = CloudRegistrationOptions{})
      .def_property("options", &CloudRegistration::options, &CloudRegistration::setOptions)
      .def(
          "process",
          [](const CloudRegistration& reg, py::array depth, const Eigen::Matrix3d& K, py::object mask) {
            if (depth.ndim() != 2) throw std::invalid_argument("depth must be a 2-D image");
            CameraIntrinsics k{
                static_cast<int>(depth.shape(1)), static_cast<int>(depth.shape(0)), K(0, 0), K(1, 1), K(0, 2), K(1, 2)};
            py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast> m;
            const std::uint8_t* mp = nullptr;
            if (!mask.is_none()) {
              m = mask.cast<py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>>();
              if (m.ndim() != 2 || m.shape(0) != depth.shape(0) || m.shape(1) != depth.shape(1)) {
                throw std::invalid_argument("mask must have the depth image's size");
              }
              mp = m.data();
            }
            RegisteredCloud out;
            if (depth.dtype().is(py::dtype::of<std::uint16_t>())) {
              auto d = depth.cast<py::array_t<std::uint16_t, py::array::c_style | py::array::forcecast>>();
              py::gil_scoped_release release;
              out = reg.processMillimetres(d.data(), k, mp);
            } else {
              auto d = depth.cast<py::array_t<float, py::array::c_style | py::array::forcecast>>();
              py::gil_scoped_release release;
              out = reg.process(d.data(), k, mp);
            }
            py::array_t<float> pts({static_cast<py::ssize_t>(out.points.size()), py::ssize_t{3}});
            auto w = pts.mutable_unchecked<2>();
            for (std::size_t i = 0; i < out.points.size(); ++i)
              for (int c = 0; c < 3; ++c) w(static_cast<py::ssize_t>(i), c) = out.points[i][c];
            py::dict info;
            info["valid_pixels"] = out.valid_pixels;
            info["after_voxel"] = out.after_voxel;
            info["warning"] = out.warning;
            return py::make_tuple(pts, info);
          },
          py::arg("depth"), py::arg("K"), py::arg("mask") = py::none(),
          "depth (H, W) float32 metres or uint16 millimetres -> ((N, 3) points in the camera frame, info)");

  py::class_<fruitpack::CloudFusionOptions>(m, "CloudFusionOptions")
      .def(py::init<>())
      .def_readwrite("voxel_size", &fruitpack::CloudFusionOptions::voxel_size)
      .def_readwrite("max_views", &fruitpack::CloudFusionOptions::max_views)
      .def_readwrite("outlier_neighbours", &fruitpack::CloudFusionOptions::outlier_neighbours)
      .def_readwrite("outlier_radius", &fruitpack::CloudFusionOptions::outlier_radius)
      .def_readwrite("label_depth_gate", &fruitpack::CloudFusionOptions::label_depth_gate);

  m.def(
      "labels_from_mask",
      [](py::array_t<float, py::array::c_style | py::array::forcecast> points, const Eigen::Matrix3d& K,
         py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast> mask, double depth_gate) {
        if (points.ndim() != 2 || points.shape(1) != 3) throw std::invalid_argument("points must be (N, 3)");
        if (mask.ndim() != 2) throw std::invalid_argument("mask must be a 2-D image");
        std::vector<Eigen::Vector3f> pts(static_cast<std::size_t>(points.shape(0)));
        auto r = points.unchecked<2>();
        for (py::ssize_t i = 0; i < points.shape(0); ++i)
          pts[static_cast<std::size_t>(i)] = {r(i, 0), r(i, 1), r(i, 2)};
        CameraIntrinsics k{
            static_cast<int>(mask.shape(1)), static_cast<int>(mask.shape(0)), K(0, 0), K(1, 1), K(0, 2), K(1, 2)};
        const auto labels = fruitpack::labelsFromMask(pts, k, mask.data(), depth_gate);
        py::array_t<std::uint8_t> out(static_cast<py::ssize_t>(labels.size()));
        std::copy(labels.begin(), labels.end(), out.mutable_data());
        return out;
      },
      py::arg("points"), py::arg("K"), py::arg("mask"), py::arg("depth_gate") = 0.0,
      "(N,) uint8: 1 where a point (camera frame) projects onto the mask, no deeper than the median depth of "
      "those that do plus depth_gate");

  py::class_<fruitpack::CloudFusion>(m, "CloudFusion")
      .def(py::init<fruitpack::CloudFusionOptions>(), py::arg("options") = fruitpack::CloudFusionOptions{})
      .def_property_readonly("options", &fruitpack::CloudFusion::options)
      .def(
          "add",
          [](fruitpack::CloudFusion& f, py::array_t<float, py::array::c_style | py::array::forcecast> points,
             py::object labels) {
            if (points.ndim() != 2 || points.shape(1) != 3) throw std::invalid_argument("points must be (N, 3)");
            const auto n = static_cast<std::size_t>(points.shape(0));
            std::vector<Eigen::Vector3f> pts(n);
            auto r = points.unchecked<2>();
            for (std::size_t i = 0; i < n; ++i)
              pts[i] = Eigen::Vector3f(r(static_cast<py::ssize_t>(i), 0), r(static_cast<py::ssize_t>(i), 1),
                                       r(static_cast<py::ssize_t>(i), 2));
            std::vector<std::uint8_t> lab;
            if (!labels.is_none()) {
              auto l = labels.cast<py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>>();
              if (l.ndim() != 1) throw std::invalid_argument("labels must be (N,)");
              lab.assign(l.data(), l.data() + l.shape(0));
            }
            f.add(std::move(pts), std::move(lab));
          },
          py::arg("points"), py::arg("labels") = py::none(),
          "one view: (N, 3) points in world, (N,) uint8 labels (1 = the target; None: all 0)")
      .def("clear", &fruitpack::CloudFusion::clear)
      .def_property_readonly("views", &fruitpack::CloudFusion::views)
      .def(
          "fused",
          [](const fruitpack::CloudFusion& f) {
            fruitpack::LabelledCloud out;
            {
              py::gil_scoped_release release;
              out = f.fused();
            }
            py::array_t<float> pts({static_cast<py::ssize_t>(out.points.size()), py::ssize_t{3}});
            auto w = pts.mutable_unchecked<2>();
            for (std::size_t i = 0; i < out.points.size(); ++i)
              for (int c = 0; c < 3; ++c) w(static_cast<py::ssize_t>(i), c) = out.points[i][c];
            py::array_t<std::uint8_t> labels(static_cast<py::ssize_t>(out.labels.size()));
            std::copy(out.labels.begin(), out.labels.end(), labels.mutable_data());
            return py::make_tuple(pts, labels);
          },
          "((M, 3) voxel centroids in world, (M,) labels)");

  // The grasp network's sampling and grouping (its ONNX graph takes these indices).
  using RowPoints = Eigen::Ref<const fruitpack::PointMatrix>;
  const auto indexArray = [](const std::vector<std::int64_t>& v, py::ssize_t rows, py::ssize_t cols) {
    py::array_t<std::int64_t> out({rows, cols});
    std::copy(v.begin(), v.end(), out.mutable_data());
    return out;
  };
  m.def(
      "farthest_point_sample",
      [indexArray](const RowPoints& points, std::size_t m) {
        std::vector<std::int64_t> idx;
        {
          py::gil_scoped_release release;
          idx = fruitpack::farthestPointSample(points, m);
        }
        return indexArray(idx, 1, static_cast<py::ssize_t>(idx.size())).reshape({static_cast<py::ssize_t>(idx.size())});
      },
      py::arg("points"), py::arg("m"),
      "(m,) int64: point 0, then each time the point farthest from those taken ((N, 3) float32 in)");
  m.def(
      "ball_query",
      [indexArray](const RowPoints& points, const RowPoints& centres, double radius, std::size_t k) {
        std::vector<std::int64_t> idx;
        {
          py::gil_scoped_release release;
          idx = fruitpack::ballQuery(points, centres, radius, k);
        }
        return indexArray(idx, centres.rows(), static_cast<py::ssize_t>(k));
      },
      py::arg("points"), py::arg("centres"), py::arg("radius"), py::arg("k"),
      "(S, k) int64: each centre's k nearest points, those beyond radius replaced by the nearest");
  m.def(
      "nearest_three",
      [indexArray](const RowPoints& fine, const RowPoints& coarse) {
        fruitpack::NearestThree nn;
        {
          py::gil_scoped_release release;
          nn = fruitpack::nearestThree(fine, coarse);
        }
        py::array_t<float> w({fine.rows(), py::ssize_t{3}});
        std::copy(nn.weights.begin(), nn.weights.end(), w.mutable_data());
        return py::make_tuple(indexArray(nn.indices, fine.rows(), 3), w);
      },
      py::arg("fine"), py::arg("coarse"),
      "((N, 3) int64, (N, 3) float32): each fine point's 3 nearest coarse points, inverse-distance weights");

  py::class_<HandBox>(m, "HandBox")
      .def(py::init<>())
      .def_readwrite("center", &HandBox::center)
      .def_readwrite("size", &HandBox::size);

  py::class_<GripperGeometry>(m, "GripperGeometry")
      .def(py::init<>())
      .def_readwrite("max_opening", &GripperGeometry::max_opening)
      .def_readwrite("finger_mount_z", &GripperGeometry::finger_mount_z)
      .def_readwrite("finger_length", &GripperGeometry::finger_length)
      .def_readwrite("finger_width", &GripperGeometry::finger_width)
      .def_readwrite("finger_thickness", &GripperGeometry::finger_thickness)
      .def_readwrite("pad_thickness", &GripperGeometry::pad_thickness)
      .def_readwrite("pad_length", &GripperGeometry::pad_length)
      .def_readwrite("hand_box", &GripperGeometry::hand_box)
      .def_readwrite("camera_housing", &GripperGeometry::camera_housing)
      .def("tcp_z", &GripperGeometry::tcpZ);

  py::class_<GripperBoxes>(m, "GripperBoxes")
      .def_readonly("body", &GripperBoxes::body)
      .def_readonly("fingers", &GripperBoxes::fingers)
      .def_readonly("closing", &GripperBoxes::closing);
  m.def("gripper_boxes", &gripperBoxes, py::arg("geometry"), py::arg("opening"),
        "the scorer's boxes in the panda_hand_tcp frame at a finger opening");

  m.def(
      "gripper_hits_workcell",
      [](const GripperGeometry& g, py::array_t<double, py::array::c_style | py::array::forcecast> grasps,
         const std::vector<double>& openings,
         const std::vector<std::tuple<std::string, Eigen::Matrix4d, Eigen::Vector3d>>& boxes, double approach,
         int samples, double margin) {
        if (grasps.ndim() != 3 || grasps.shape(1) != 4 || grasps.shape(2) != 4)
          throw std::invalid_argument("grasps must be (N, 4, 4) poses");
        std::vector<Eigen::Isometry3d> poses(static_cast<std::size_t>(grasps.shape(0)));
        for (std::size_t i = 0; i < poses.size(); ++i)
          poses[i] = toIso(Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(grasps.data() + 16 * i));
        std::vector<WorldBox> world;
        for (const auto& [name, pose, half] : boxes) world.push_back({name, toIso(pose), half});
        const auto hits = gripperHitsWorkcell(g, poses, openings, world, approach, samples, margin);
        return std::vector<bool>(hits.begin(), hits.end());
      },
      py::arg("geometry"), py::arg("grasps"), py::arg("openings"), py::arg("boxes"), py::arg("approach"),
      py::arg("samples") = 3, py::arg("margin") = 0.0,
      "per grasp (tcp poses in world): whether body or fingers overlap a (name, pose, half size) box at the grasp "
      "or on the approach from `approach` m back");

  py::class_<ScoringCloud>(m, "ScoringCloud")
      .def(py::init([](py::array_t<float, py::array::c_style | py::array::forcecast> points, double cell_size) {
             if (points.ndim() != 2 || points.shape(1) != 3) throw std::invalid_argument("points must be (M, 3)");
             std::vector<Eigen::Vector3f> pts(static_cast<std::size_t>(points.shape(0)));
             for (std::size_t i = 0; i < pts.size(); ++i)
               pts[i] = Eigen::Map<const Eigen::Vector3f>(points.data() + 3 * i);
             py::gil_scoped_release release;
             return ScoringCloud(std::move(pts), cell_size);
           }),
           py::arg("points"), py::arg("cell_size") = 0.02,
           "(M, 3) points indexed once for GripperCollisionScorer.score (many candidate sets, one cloud)")
      .def("__len__", &ScoringCloud::size);

  // Both score overloads: the inputs checked and converted here, the counts as (N, 3) int32.
  const auto scoreWith = [](const GripperCollisionScorer& scorer, const py::array_t<double>& grasps,
                            const py::array_t<double>& openings, const py::object& target, auto&& run) {
    if (grasps.ndim() != 3 || grasps.shape(1) != 4 || grasps.shape(2) != 4)
      throw std::invalid_argument("grasps must be (N, 4, 4) poses");
    if (openings.ndim() != 1 || openings.shape(0) != grasps.shape(0))
      throw std::invalid_argument("openings must be (N,), one per grasp");
    const auto n = static_cast<std::size_t>(grasps.shape(0));
    std::vector<Eigen::Isometry3d> poses(n);
    for (std::size_t i = 0; i < n; ++i)
      poses[i] = toIso(Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(grasps.data() + 16 * i));
    std::vector<double> open(openings.data(), openings.data() + n);
    std::vector<std::uint8_t> tgt;
    if (!target.is_none()) {
      auto t = target.cast<py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>>();
      tgt.assign(t.data(), t.data() + t.size());
    }
    std::vector<GraspCollisionCounts> counts;
    {
      py::gil_scoped_release release;
      counts = run(scorer, poses, open, tgt);
    }
    py::array_t<std::int32_t> out({static_cast<py::ssize_t>(n), py::ssize_t{3}});
    auto w = out.mutable_unchecked<2>();
    for (std::size_t i = 0; i < n; ++i) {
      const auto k = static_cast<py::ssize_t>(i);
      w(k, 0) = counts[i].body;
      w(k, 1) = counts[i].finger;
      w(k, 2) = counts[i].collateral;
    }
    return out;
  };
  using Doubles = py::array_t<double, py::array::c_style | py::array::forcecast>;
  py::class_<GripperCollisionScorer>(m, "GripperCollisionScorer")
      .def(py::init<GripperGeometry, double>(), py::arg("geometry"), py::arg("cell_size") = 0.02)
      .def_property_readonly("geometry", &GripperCollisionScorer::geometry)
      .def_property_readonly("cell_size", &GripperCollisionScorer::cellSize)
      .def(
          "score",
          [scoreWith](const GripperCollisionScorer& scorer, Doubles grasps, Doubles openings, const ScoringCloud& cloud,
                      py::object target) {
            return scoreWith(scorer, grasps, openings, target,
                             [&cloud](const GripperCollisionScorer& s, const auto& poses, const auto& open,
                                      const auto& tgt) { return s.score(poses, open, cloud, tgt); });
          },
          py::arg("grasps"), py::arg("openings"), py::arg("points"), py::arg("target") = py::none())
      .def(
          "score",
          [scoreWith](const GripperCollisionScorer& scorer, Doubles grasps, Doubles openings,
                      py::array_t<float, py::array::c_style | py::array::forcecast> points, py::object target) {
            if (points.ndim() != 2 || points.shape(1) != 3) throw std::invalid_argument("points must be (M, 3)");
            std::vector<Eigen::Vector3f> pts(static_cast<std::size_t>(points.shape(0)));
            for (std::size_t i = 0; i < pts.size(); ++i)
              pts[i] = Eigen::Map<const Eigen::Vector3f>(points.data() + 3 * i);
            return scoreWith(scorer, grasps, openings, target,
                             [&pts](const GripperCollisionScorer& s, const auto& poses, const auto& open,
                                    const auto& tgt) { return s.score(poses, open, pts, tgt); });
          },
          py::arg("grasps"), py::arg("openings"), py::arg("points"), py::arg("target") = py::none(),
          "(N, 4, 4) tcp poses, (N,) openings, (M, 3) points or a ScoringCloud, (M,) target flags -> (N, 3) int32 "
          "counts: body, finger, collateral");

  py::class_<WorkcellGeometry>(m, "WorkcellGeometry")
      .def(py::init<>())
      .def_readwrite("table_center", &WorkcellGeometry::table_center)
      .def_readwrite("table_size", &WorkcellGeometry::table_size)
      .def_readwrite("crate_center", &WorkcellGeometry::crate_center)
      .def_readwrite("crate_inner_size", &WorkcellGeometry::crate_inner_size)
      .def_readwrite("crate_wall", &WorkcellGeometry::crate_wall)
      .def_readwrite("crate_floor", &WorkcellGeometry::crate_floor)
      .def_readwrite("crate_yaw", &WorkcellGeometry::crate_yaw)
      .def_readwrite("crate_position_tolerance", &WorkcellGeometry::crate_position_tolerance)
      .def_readwrite("crate_yaw_tolerance", &WorkcellGeometry::crate_yaw_tolerance)
      .def_readwrite("tray_center", &WorkcellGeometry::tray_center)
      .def_readwrite("tray_yaw", &WorkcellGeometry::tray_yaw)
      .def_readwrite("tray_rows", &WorkcellGeometry::tray_rows)
      .def_readwrite("tray_cols", &WorkcellGeometry::tray_cols)
      .def_readwrite("tray_pitch", &WorkcellGeometry::tray_pitch)
      .def_readwrite("tray_plate", &WorkcellGeometry::tray_plate)
      .def_readwrite("tray_rim_height", &WorkcellGeometry::tray_rim_height)
      .def_readwrite("reject_center", &WorkcellGeometry::reject_center)
      .def_readwrite("reject_inner_size", &WorkcellGeometry::reject_inner_size)
      .def_readwrite("reject_wall", &WorkcellGeometry::reject_wall)
      .def_readwrite("reject_floor", &WorkcellGeometry::reject_floor);
  const auto box_tuples = [](const std::vector<WorldBox>& boxes) {
    std::vector<std::tuple<std::string, Eigen::Matrix4d, Eigen::Vector3d>> out;
    for (const auto& b : boxes) out.emplace_back(b.name, b.pose.matrix(), b.half_size);
    return out;
  };
  m.def(
      "workcell_boxes", [box_tuples](const WorkcellGeometry& g) { return box_tuples(workcellBoxes(g)); },
      py::arg("geometry"), "(name, 4x4 pose of the centre, half sizes) of the workcell's furniture");
  m.def(
      "keep_out_boxes", [box_tuples](const WorkcellGeometry& g) { return box_tuples(keepOutBoxes(g)); },
      py::arg("geometry"), "workcell_boxes with the crate walls grown by their placement tolerance");
  m.def("clearance_height", &clearanceHeight, py::arg("geometry"), py::arg("above_rim"),
        "m: the height the planner's via points keep the TCP at, the crate rim plus above_rim");
  m.def("crate_wall_tolerance", &crateWallTolerance, py::arg("geometry"),
        "m: how far a crate wall may lie off its place within the crate's placement tolerances");

  py::class_<ControllerLimits>(m, "ControllerLimits")
      .def(py::init<>())
      .def_readwrite("position_min", &ControllerLimits::position_min)
      .def_readwrite("position_max", &ControllerLimits::position_max)
      .def_readwrite("velocity_max", &ControllerLimits::velocity_max)
      .def_readwrite("acceleration_max", &ControllerLimits::acceleration_max)
      .def_readwrite("jerk_max", &ControllerLimits::jerk_max)
      .def_readwrite("position_margin", &ControllerLimits::position_margin);
  py::class_<JointVelocityController>(m, "JointVelocityController")
      .def(py::init<ControllerLimits>())
      .def(
          "start",
          [](JointVelocityController& c, const std::vector<ArmVector>& states, const std::vector<ArmVector>& controls,
             const std::vector<ArmMatrix>& gains, double dt, double t0, double scaling) {
            ReferencePlan p{states, controls, gains, dt};
            return c.start(p, t0, scaling);
          },
          py::arg("states"), py::arg("controls"), py::arg("gains"), py::arg("dt"), py::arg("t0"),
          py::arg("velocity_scaling") = 1.0)
      .def("update", &JointVelocityController::update, py::arg("t"), py::arg("q"), py::arg("period"))
      .def("stop", &JointVelocityController::stop)
      .def_property_readonly("mode", [](const JointVelocityController& c) { return toString(c.mode()); })
      .def_property_readonly("progress", &JointVelocityController::progress)
      .def_property_readonly("tracking_error", &JointVelocityController::trackingError)
      .def_property_readonly("finished", &JointVelocityController::finished)
      .def("stop_time_bound", &JointVelocityController::stopTimeBound);

  m.def(
      "solve_ik",
      [](const RobotKinematics& k, const Eigen::Matrix4d& target, const JointVector& seed) {
        const IkResult r = solveIk(k, toIso(target), seed);
        return py::make_tuple(r.q, r.converged, r.position_error, r.orientation_error);
      },
      py::arg("kinematics"), py::arg("target"), py::arg("seed"),
      "damped least-squares IK within the limits: (q, converged, position_error, orientation_error)");

  py::class_<PoseKeypoint>(m, "PoseKeypoint")
      .def(py::init([](int step, const Eigen::Matrix4d& target, double wp, double wr, const Eigen::Matrix4d& tool) {
             PoseKeypoint kp;
             kp.step = step;
             kp.target = toIso(target);
             kp.position_weight = wp;
             kp.orientation_weight = wr;
             kp.tool = toIso(tool);
             return kp;
           }),
           py::arg("step"), py::arg("target"), py::arg("position_weight") = 1.0e3,
           py::arg("orientation_weight") = 3.0e2, py::arg("tool") = Eigen::Matrix4d::Identity());

  py::class_<IlqrOptions>(m, "IlqrOptions")
      .def(py::init<>())
      .def_readwrite("dt", &IlqrOptions::dt)
      .def_readwrite("max_iterations", &IlqrOptions::max_iterations)
      .def_readwrite("tolerance", &IlqrOptions::tolerance)
      .def_readwrite("control_weight", &IlqrOptions::control_weight)
      .def_readwrite("limit_weight", &IlqrOptions::limit_weight)
      .def_readwrite("joint_margin", &IlqrOptions::joint_margin)
      .def_readwrite("velocity_fraction", &IlqrOptions::velocity_fraction)
      .def_readwrite("smoothness_weight", &IlqrOptions::smoothness_weight)
      .def_readwrite("warm_start", &IlqrOptions::warm_start);

  py::class_<IlqrPlanner>(m, "IlqrPlanner")
      .def(py::init<const RobotKinematics&, const JointVector&, IlqrOptions>(), py::arg("kinematics"),
           py::arg("velocity_limits"), py::arg("options") = IlqrOptions{}, py::keep_alive<1, 2>())
      .def(
          "plan",
          [](const IlqrPlanner& p, const JointVector& q0, int horizon, const std::vector<PoseKeypoint>& kps) {
            MotionPlan mp;
            mp.ilqr = p.plan(q0, horizon, kps);
            mp.feasible = mp.ilqr.reason != StopReason::InvalidInput;
            mp.reason = mp.ilqr.message;
            for (const auto& kp : kps) mp.keypoint_steps.push_back(kp.step);
            return planToDict(mp);
          },
          py::arg("q0"), py::arg("horizon"), py::arg("keypoints"));

  auto motion_options =
      py::class_<MotionOptions>(m, "MotionOptions")
          .def(py::init<>())
          .def_readwrite("clearance_height", &MotionOptions::clearance_height)
          .def_readwrite("gripper_opening", &MotionOptions::gripper_opening)
          .def_readwrite("collision_substeps", &MotionOptions::collision_substeps)
          .def_readwrite("line_position_weight", &MotionOptions::line_position_weight)
          .def_readwrite("line_orientation_weight", &MotionOptions::line_orientation_weight)
          .def_static(
              "configured_names",
              [] {
                std::vector<std::string> names;
                MotionOptions o;
                forEachConfiguredField(o, [&](const char* name, auto&) { names.emplace_back(name); });
                return names;
              },
              "the fields fruitpack.yaml's motion section sets (fruitpack::forEachConfiguredField)")
          .def(
              "update",
              [](MotionOptions& o, const py::dict& values) {
                MotionOptions changed = o;  // all or nothing: a bad key or type leaves o as it was
                for (const auto& [key, value] : values) setConfiguredField(changed, py::str(key), value);
                o = changed;
              },
              py::arg("values"), "configured fields by fruitpack.yaml's motion keys; an unknown key is an error")
          .def(
              "as_dict",
              [](const MotionOptions& o) {
                py::dict d;
                forEachConfiguredField(o, [&](const char* name, const auto& field) { d[name] = field; });
                return d;
              },
              "the configured fields by name");
  // The configured fields as attributes too, from the same list.
  MotionOptions names;
  forEachConfiguredField(names, [&](const char* name, auto&) {
    motion_options.def_property(
        name, [name](const MotionOptions& o) { return configuredField(o, name); },
        [name](MotionOptions& o, const py::object& v) { setConfiguredField(o, name, v); });
  });

  py::class_<MotionPlanner>(m, "MotionPlanner")
      .def(py::init([](const std::string& urdf, const Eigen::Matrix4d& tcp_to_camera,
                       const std::vector<std::tuple<std::string, Eigen::Matrix4d, Eigen::Vector3d>>& boxes,
                       const MotionOptions& options, const IlqrOptions& ilqr, const ArmVector& acceleration_max,
                       const ArmVector& jerk_max) {
             std::vector<WorldBox> world;
             for (const auto& [name, pose, half] : boxes) world.push_back({name, toIso(pose), half});
             return std::make_unique<MotionPlanner>(urdf, toIso(tcp_to_camera), world, options, ilqr,
                                                    JointDynamicsLimits{acceleration_max, jerk_max});
           }),
           py::arg("urdf_xml"), py::arg("tcp_to_camera"), py::arg("boxes"), py::arg("options") = MotionOptions{},
           py::arg("ilqr") = IlqrOptions{}, py::arg("acceleration_max") = ArmVector::Zero(),
           py::arg("jerk_max") = ArmVector::Zero(),
           "boxes: (name, 4x4 pose of the box centre, half sizes) of the workcell; acceleration_max, jerk_max: the "
           "description's joint limits, for retiming (zero: plans are not retimed)")
      .def("viewpoint", [](const MotionPlanner& p, const JointVector& q0,
                           const Eigen::Matrix4d& cam) { return planToDict(p.viewpoint(q0, toIso(cam))); })
      .def(
          "grasp",
          [](const MotionPlanner& p, const JointVector& q0, const Eigen::Matrix4d& g, double opening) {
            return planToDict(p.grasp(q0, toIso(g), opening));
          },
          py::arg("q0"), py::arg("grasp_pose"), py::arg("opening") = 0.0,
          "opening: the fingers' opening during the approach (m), for the collision check; 0: fully open")
      .def(
          "dispose",
          [](const MotionPlanner& p, const JointVector& q0, const Eigen::Matrix4d& g, const Eigen::Matrix4d& cell,
             double opening, double carried_acceleration) {
            return planToDict(p.dispose(q0, toIso(g), toIso(cell), opening, carried_acceleration));
          },
          py::arg("q0"), py::arg("grasp_pose"), py::arg("cell_pose"), py::arg("opening") = 0.0,
          py::arg("carried_acceleration") = std::numeric_limits<double>::infinity(),
          "opening: the fingers' opening while they carry the fruit (m); 0: fully open. carried_acceleration "
          "(m/s^2): the TCP's bound in a retimed dispose (the held fruit's friction)")
      .def("return_to_view",
           [](const MotionPlanner& p, const JointVector& q0, const Eigen::Matrix4d& cell, const Eigen::Matrix4d& cam) {
             return planToDict(p.returnToView(q0, toIso(cell), toIso(cam)));
           })
      .def(
          "push",
          [](const MotionPlanner& p, const JointVector& q0, const Eigen::Matrix4d& start, const Eigen::Matrix4d& end) {
            return planToDict(p.push(q0, toIso(start), toIso(end)));
          },
          py::arg("q0"), py::arg("start"), py::arg("end"), "the fingers closed: down to start, on to end")
      .def(
          "back_off",
          [](const MotionPlanner& p, const Eigen::Matrix4d& pose, double extra_height) {
            return toMat(p.backOff(toIso(pose), extra_height));
          },
          py::arg("pose"), py::arg("extra_height") = 0.0)
      .def("options", [](const MotionPlanner& p) { return p.options(); })
      .def("set_options", &MotionPlanner::setOptions, "new horizons, threshold, escape knots: the reason if refused")
      .def("allow_contact", [](MotionPlanner& p, const std::string& link,
                               const std::string& box) { p.collisionChecker().allow(link, box); })
      .def(
          "collision",
          [](const MotionPlanner& p, const JointVector& q, double opening, double carried_radius) -> py::object {
            const auto c = p.collisionChecker().check(q, opening, carried_radius);
            if (!c) return py::none();
            return py::make_tuple(c->link, c->obstacle);
          },
          py::arg("q"), py::arg("opening") = 0.08, py::arg("carried_radius") = 0.0);
}
