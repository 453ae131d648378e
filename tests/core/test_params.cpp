// Preferences (SPEC 8): the registry, conf/parameters.xml and validation.
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>

#include "test_util.h"
#include "uwbsim/error.h"
#include "uwbsim/params.h"
#include "uwbsim/scenario.h"

namespace uwbsim {
namespace {


TEST(Params, ShippedConfHoldsEveryPreferenceAndNothingElse) {
  const std::string xml = test::slurp("conf/parameters.xml");
  for (const ParamInfo& i : param_table())
    EXPECT_NE(xml.find("<" + i.key + ">"), std::string::npos) << i.key << " missing from conf/parameters.xml";
  // Loading rejects unknown keys, so loading it proves there is nothing else.
  EXPECT_NO_THROW(test::params());
}

TEST(Params, ReadmeDocumentsEveryPreference) {
  const std::string readme = test::slurp("README.md");
  for (const ParamInfo& i : param_table())
    EXPECT_NE(readme.find("`" + i.key + "`"), std::string::npos) << i.key << " not in the README reference";
}

TEST(Params, ContractKeysExist) {
  std::set<std::string> keys;
  for (const ParamInfo& i : param_table()) keys.insert(i.key);
  for (const char* k : {"scheme", "coverage", "ranging_hz", "duration_s", "agents", "trajectory_file", "seed"})
    EXPECT_TRUE(keys.count(k)) << k;
}

TEST(Params, DefaultsAreTheReferenceScenario) {
  Params p = test::params();
  EXPECT_EQ(p.anchors.size(), 8u);
  EXPECT_EQ(p.sim_hz, 1000);
  EXPECT_EQ(p.control_hz, 100);
  EXPECT_EQ(p.ekf_hz, 250);
  EXPECT_EQ(p.anchor_rate_hz, 50);
  EXPECT_DOUBLE_EQ(p.sigma_tdoa_m, 0.22);
  EXPECT_DOUBLE_EQ(p.sigma_twr_m, 0.16);
  EXPECT_DOUBLE_EQ(p.zone_size_x_m, 13.0);
  EXPECT_DOUBLE_EQ(p.zone_size_y_m, 6.5);
  EXPECT_DOUBLE_EQ(p.duration_s, 65.0);
}

TEST(Params, ResolvedCopyReadsBackToTheSameValues) {
  const std::string d = test::temp_dir("params");
  Params p = test::params({"agents=7", "ranging_hz=12.5", "anchors=1,2; 3,4.5; -1,0"});
  write_resolved_params(p, d + "/r.xml");
  const Params q = compile_scenario(load_params_file(d + "/r.xml"), "test")->prefs;
  for (const ParamInfo& i : param_table()) {
    if (i.key == "scheme" || i.key == "agent" || i.key == "controller") continue;  // written resolved
    EXPECT_EQ(param_value_text(p, i.key), param_value_text(q, i.key)) << i.key;
  }
  EXPECT_EQ(q.scheme, p.scheme);
}

std::string error_of(const std::string& xml_body, const std::string& name = "bad.xml") {
  const std::string d = test::temp_dir("xml");
  const std::string path = d + "/" + name;
  std::ofstream(path) << xml_body;
  try {
    compile_scenario(load_params_file(path), path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Params, BadXmlNamesFileLineKeyAndExpectation) {
  std::string e = error_of("<parameters>\n<agents>3</agents>\n<duration_s>5\n</parameters>\n");
  EXPECT_NE(e.find("bad.xml:"), std::string::npos) << e;
  EXPECT_NE(e.find("malformed XML"), std::string::npos) << e;

  e = error_of("<parameters>\n  <agents>3</agents>\n  <agnets>3</agnets>\n</parameters>\n");
  EXPECT_NE(e.find("bad.xml:3"), std::string::npos) << e;
  EXPECT_NE(e.find("'agnets'"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown preference"), std::string::npos) << e;

  e = error_of("<parameters>\n  <ranging_hz>fast</ranging_hz>\n</parameters>\n");
  EXPECT_NE(e.find("bad.xml:2: 'ranging_hz': 'fast' is not a number"), std::string::npos) << e;

  e = error_of("<parameters>\n  <agents>0</agents>\n</parameters>\n");
  EXPECT_NE(e.find("'agents': value 0 is out of range (expected a value in [1, "), std::string::npos) << e;

  e = error_of("<parameters>\n  <coverage>partial</coverage>\n</parameters>\n");
  EXPECT_NE(e.find("expected one of full|limited"), std::string::npos) << e;

  e = error_of("<parameters>\n  <agents>2</agents>\n  <agents>3</agents>\n</parameters>\n");
  EXPECT_NE(e.find("given twice"), std::string::npos) << e;

  e = error_of("<prefs></prefs>\n");
  EXPECT_NE(e.find("<parameters> as the root element"), std::string::npos) << e;

  e = error_of("<parameters><ekf_hz>300</ekf_hz></parameters>");
  EXPECT_NE(e.find("'ekf_hz': 300 does not divide sim_hz=1000"), std::string::npos) << e;

  e = error_of("<parameters><anchors>1,2</anchors></parameters>");
  EXPECT_NE(e.find("between 2 and 100000 anchors"), std::string::npos) << e;

  e = error_of("<parameters><disabled_anchors>9</disabled_anchors></parameters>");
  EXPECT_NE(e.find("anchor index 9 does not exist"), std::string::npos) << e;

  e = error_of("<parameters><stagger_agents>maybe</stagger_agents></parameters>");
  EXPECT_NE(e.find("expected true or false"), std::string::npos) << e;

  // Told TDOA biases with a robust update would be silently unused (the consider states are in the plain update).
  e = error_of("<parameters><robust>huber</robust><ekf_link_bias_sigma_m>0.1</ekf_link_bias_sigma_m></parameters>");
  EXPECT_NE(e.find("'ekf_link_bias_sigma_m': told TDOA biases (consider states) with robust=huber"), std::string::npos) << e;

  // The TDOA recovery rule widens the plain update only, and a gate inside its bound would reject first.
  e = error_of("<parameters><robust>gate</robust><ekf_tdoa_recover_sigma>5</ekf_tdoa_recover_sigma></parameters>");
  EXPECT_NE(e.find("'ekf_tdoa_recover_sigma': set with robust=gate"), std::string::npos) << e;
  e = error_of("<parameters><gate_sigma>4</gate_sigma><ekf_tdoa_recover_sigma>5</ekf_tdoa_recover_sigma></parameters>");
  EXPECT_NE(e.find("'ekf_tdoa_recover_sigma': 5 with gate_sigma=4: the gate would reject"), std::string::npos) << e;
}

TEST(Params, OverridesAreValidatedLikeTheFile) {
  Params p = test::params();
  EXPECT_THROW(apply_override(p, "agents", "command line"), InputError);
  EXPECT_THROW(apply_override(p, "nope=1", "command line"), InputError);
  EXPECT_THROW(apply_override(p, "seed=-3", "command line"), InputError);
  EXPECT_THROW(apply_override(p, "duration_s=1e999", "command line"), InputError);
  apply_override(p, "scheme=cu", "command line");
  EXPECT_EQ(p.scheme, "cu");
}


TEST(Scenario, ErrorsFoundWhenCompilingNameTheLineOfTheKey) {
  // control_hz = 7 is in range but does not divide sim_hz: found by the compiler, after loading.
  const std::string e = error_of("<parameters>\n  <agents>2</agents>\n  <control_hz>7</control_hz>\n</parameters>\n");
  EXPECT_NE(e.find("bad.xml:3: 'control_hz': 7 does not divide sim_hz=1000"), std::string::npos) << e;
  // The same from the command line names the command line.
  Params p = test::params();
  apply_override(p, "control_hz=7", "command line (--set)");
  try {
    compile_scenario(p, "conf/parameters.xml");
    ADD_FAILURE() << "no error";
  } catch (const InputError& ex) {
    EXPECT_NE(std::string(ex.what()).find("command line (--set): 'control_hz'"), std::string::npos) << ex.what();
  }
}

TEST(Scenario, CompiledOnceWithEnumsResolvedPluginsAndDerivedTicks) {
  const auto s = test::scenario({"agents=3", "engine=serial", "coverage=full", "scheme=cu", "ranging_hz=20"});
  EXPECT_EQ(s->engine, EngineKind::kSerial);
  EXPECT_EQ(s->coverage, Coverage::kFull);
  ASSERT_NE(s->scheme, nullptr);
  EXPECT_EQ(s->scheme->name, "cu");
  EXPECT_TRUE(s->scheme->peer_covariance);
  EXPECT_EQ(s->ticks_per_ekf, 4);
  EXPECT_EQ(s->epoch_ticks, 10) << "the TWR latency";
  EXPECT_DOUBLE_EQ(s->twr_period_ticks, 50.0);
  ASSERT_EQ(s->agents.size(), 3u);
  EXPECT_EQ(s->agents[0].trajectory, s->agents[2].trajectory) << "the shared trajectory is loaded once";
  EXPECT_DOUBLE_EQ(s->agents[1].offset_s, 65.0 / 3);
}

}  // namespace
}  // namespace uwbsim
