// The SystemBuilder checks every field and names the element and the field;
// the system text writes and reads each kind through the same field table.
#include <gtest/gtest.h>

#include "alexcore/aerodynamics.hpp"
#include "alexcore/serialization.hpp"
#include "alexcore/system_builder.hpp"

using namespace alexcore;

namespace {

System two_bodies() {
  Inertia I;
  I.mass = 1.0;
  I.I_com = Vector3(0.1, 0.1, 0.1).asDiagonal();
  ModelBuilder b;
  b.add_body("a", "world", JointType::Revolute, SE3(), I);
  b.add_body("b", "a", JointType::Revolute, SE3(Matrix3::Identity(), Vector3(0, 0, -1)), I);
  System sys;
  sys.model = b.build();
  sys.parameters.add("k", 100.0);
  sys.input_names = {"delta"};
  return sys;
}

std::string error_of(System& sys, const std::string& kind, const ElementFields& fields) {
  try {
    SystemBuilder(sys).add(kind, "e", fields);
  } catch (const ModelError& e) {
    return e.what();
  }
  return "";
}

const ElementFields kLine = {{"body_a", -1}, {"point_a", VectorX(Vector3(1, 0, 0))},
                             {"body_b", 1}, {"point_b", VectorX(Vector3::Zero())}};

}  // namespace

TEST(SystemBuilder, NamesTheElementAndTheField) {
  System sys = two_bodies();
  ElementFields f = kLine;
  EXPECT_EQ(error_of(sys, "distance", f), "constraint 'e'.length: is required");
  f["length"] = -1.0;
  EXPECT_EQ(error_of(sys, "distance", f), "constraint 'e'.length: must be positive");
  f["length"] = 1.0;
  f["body_b"] = 2;
  EXPECT_EQ(error_of(sys, "distance", f), "constraint 'e'.body_b: body index 2 out of range [-1, 1]");
  f["body_b"] = -1;
  EXPECT_EQ(error_of(sys, "distance", f), "constraint 'e'.body_b: both points are on the same body");
  f = kLine;
  f["lenght"] = 1.0;
  EXPECT_NE(error_of(sys, "coincident", f).find("constraint 'e'.lenght: unknown field (known: body_a"),
            std::string::npos);
  EXPECT_EQ(error_of(sys, "joint_spring_damper", {{"body", 0}, {"dof", 1}}),
            "force 'e'.dof: joint 'a' has no dof 1");
  EXPECT_EQ(error_of(sys, "joint_spring_damper", {{"body", 0}, {"dof", 0}, {"stiffness", std::string("kk")}}),
            "force 'e'.stiffness: unknown parameter 'kk'");
  f = kLine;
  f["input"] = std::string("brake");
  EXPECT_EQ(error_of(sys, "control_line", f), "force 'e'.input: unknown input channel 'brake'");
  EXPECT_NE(error_of(sys, "spring", {}).find("element 'e': unknown kind 'spring' (known: coincident, distance"),
            std::string::npos);
  EXPECT_TRUE(sys.constraints.empty() && sys.forces.empty());
}

TEST(SystemBuilder, DefaultsAndParametersReachTheElement) {
  System sys = two_bodies();
  ElementFields f = kLine;
  f["input"] = std::string("delta");
  f["k"] = std::string("k");
  SystemBuilder(sys).add("control_line", "line", f);
  const auto& line = dynamic_cast<const ControlLine&>(*sys.forces.at(0));
  EXPECT_EQ(line.name, "line");
  EXPECT_EQ(line.k.index, 0);
  EXPECT_EQ(line.gain.value, 1.0);  // the kind's default
  EXPECT_EQ(line.body_a, -1);
  EXPECT_EQ(line.a, Vector3(1, 0, 0));
}

TEST(SystemBuilder, TheSystemTextWritesAndReadsEachForceKindThroughItsFields) {
  System sys = two_bodies();
  ElementFields spring = kLine;
  spring["stiffness"] = std::string("k");
  spring["tension_only"] = true;
  spring["curve_x"] = VectorX(Vector3(0, 1, 2));
  spring["curve_f"] = VectorX(Vector3(0, 5, 20));
  SystemBuilder(sys).add("point_spring_damper", "spring", spring);
  SystemBuilder(sys).add("joint_spring_damper", "hinge", {{"body", 1}, {"dof", 0}, {"damping", 2.5}});
  const std::string text = serialize_system(sys);
  EXPECT_NE(text.find("force point_spring_damper spring\n  points -1 1 0 0 1 0 0 0\n  law 0 0 -1 0 -1 0 1\n"
                      "  curve 3 0 1 2 3 0 5 20\n"),
            std::string::npos);
  EXPECT_EQ(serialize_system(deserialize_system(text)), text);
  // The reader checks what the builder checks.
  const std::string bad = text.substr(0, text.find("  curve 3")) + "  curve 3 0 2 1 3 0 5 20\n" +
                          text.substr(text.find("force joint_spring_damper"));
  try {
    deserialize_system(bad);
    FAIL() << "a decreasing curve was read";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("(force element 'spring'): curve_x: must increase"), std::string::npos)
        << e.what();
  }
}

TEST(SystemBuilder, TheTableListsEveryKindOnce) {
  std::vector<std::string> kinds;
  for (const ElementKind& k : element_kinds()) kinds.push_back(k.name);
  EXPECT_EQ(kinds, (std::vector<std::string>{"coincident", "distance", "hinge", "weld", "joint_spring_damper",
                                             "point_spring_damper", "control_line", "parafoil_aero",
                                             "apparent_mass"}));
  const ElementKind& aero = element_kinds()[7];
  EXPECT_TRUE(aero.is_force);
  EXPECT_EQ(aero.fields.size(), 4 + 3 + 5 + ParafoilAerodynamics::parameter_names().size());  // bodies, inputs, wind
}
