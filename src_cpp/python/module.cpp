// pybind11 module `fruitpack._core`: the C++ core as Python sees it.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "fruitpack/robot_kinematics.hpp"

namespace py = pybind11;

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
          "forward", [](const fruitpack::RobotKinematics& k, const fruitpack::JointVector& q) {
            return Eigen::Matrix4d(k.forward(q).matrix());
          },
          py::arg("q"), "4x4 pose of the tip in the base frame")
      .def("jacobian", &fruitpack::RobotKinematics::jacobian, py::arg("q"),
           "6xN geometric Jacobian (linear; angular) in the base frame at the tip")
      .def("within_limits", &fruitpack::RobotKinematics::withinLimits, py::arg("q"), py::arg("margin") = 0.0);
}
