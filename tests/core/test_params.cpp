// The parameter table: validation messages, --set overrides, files, and the generated docs.
#include <cmath>
#include <fstream>
#include <limits>

#include <gtest/gtest.h>

#include "monoscope/error.h"
#include "monoscope/motion.h"
#include "monoscope/params.h"
#include "test_support.h"

using namespace monoscope;

TEST(Params, DefaultsAreValidAndMatchOptionsStructs) {
  ParamSet p;
  std::string why;
  EXPECT_TRUE(p.validate(&why)) << why;
  const MotionOptions fromTable = MotionOptions::fromParams(p);
  const MotionOptions inClass;
  EXPECT_EQ(fromTable.alpha_for, inClass.alpha_for);
  EXPECT_EQ(fromTable.motion_model, inClass.motion_model);
  EXPECT_EQ(p.seed(), 42u);
}

TEST(Params, EveryParameterHasUnitRangeAndHelp) {
  for (const auto& d : ParamTable::global().defs()) {
    EXPECT_FALSE(d.help.empty()) << d.name;
    EXPECT_FALSE(d.group.empty()) << d.name;
    if (d.kind == ParamKind::Real) {
      EXPECT_LT(d.min, d.max) << d.name;
    }
  }
}

TEST(Params, NegativeAlphaNamesParameterAndRule) {
  ParamSet p;
  std::string why;
  EXPECT_FALSE(p.setText("alpha_for", "-0.1", &why));
  EXPECT_NE(why.find("alpha_for"), std::string::npos) << why;
  EXPECT_NE(why.find("[0, 5]"), std::string::npos) << why;
  EXPECT_EQ(p.real("alpha_for"), ParamSet().real("alpha_for"));  // unchanged
}

TEST(Params, NaNAndInfinityRejected) {
  ParamSet p;
  std::string why;
  EXPECT_FALSE(p.setText("alpha_rot", "nan", &why));
  EXPECT_NE(why.find("finite"), std::string::npos) << why;
  EXPECT_FALSE(p.set("alpha_rot", std::numeric_limits<double>::quiet_NaN(), &why));
  EXPECT_NE(why.find("alpha_rot"), std::string::npos) << why;
  EXPECT_FALSE(p.setText("alpha_rot", "inf", &why));
}

TEST(Params, UnknownNameAndMalformedOverride) {
  ParamSet p;
  std::string why;
  EXPECT_FALSE(p.applyOverride("alpha_fwd=0.1", &why));
  EXPECT_NE(why.find("unknown parameter 'alpha_fwd'"), std::string::npos) << why;
  EXPECT_FALSE(p.applyOverride("alpha_for", &why));
  EXPECT_NE(why.find("name=value"), std::string::npos) << why;
  EXPECT_FALSE(p.applyOverride("alpha_for=0.1x", &why));
  EXPECT_NE(why.find("not a number"), std::string::npos) << why;
  EXPECT_TRUE(p.applyOverride("alpha_for=0.25", &why)) << why;
  EXPECT_EQ(p.real("alpha_for"), 0.25);
}

TEST(Params, IntegersBooleansChoices) {
  ParamSet p;
  std::string why;
  EXPECT_FALSE(p.setText("seed", "1.5", &why));
  EXPECT_NE(why.find("integer"), std::string::npos) << why;
  EXPECT_FALSE(p.setText("preview_samples", "0", &why));
  EXPECT_TRUE(p.setText("motion_model", "rfr", &why)) << why;
  EXPECT_EQ(p.choice("motion_model"), "rfr");
  EXPECT_FALSE(p.setText("motion_model", "spline", &why));
  EXPECT_NE(why.find("fsr|rfr"), std::string::npos) << why;
  EXPECT_THROW(p.real("motion_model"), Error);
}

TEST(Params, FileRoundTripAndSubset) {
  const std::string dir = test::tempDir("params");
  ParamSet p;
  p.setOrThrow("alpha_for", 0.125);
  p.setOrThrow("motion_model", std::string("rfr"));
  p.setOrThrow("seed", 7.0);
  p.save(dir + "/a.json");
  ParamSet q;
  q.load(dir + "/a.json");
  EXPECT_EQ(p, q);
  EXPECT_TRUE(q.differences(p).empty());
  {
    std::ofstream(dir + "/b.json") << R"({"format":"monoscope-params","version":1,"params":{"alpha_rot":0.3}})";
  }
  q.load(dir + "/b.json");
  EXPECT_EQ(q.real("alpha_rot"), 0.3);
  EXPECT_EQ(q.real("alpha_for"), 0.125);  // untouched
}

TEST(Params, BadFilesNameFileLineAndParameterAndChangeNothing) {
  const std::string dir = test::tempDir("params");
  ParamSet p;
  p.setOrThrow("alpha_for", 0.5);
  const ParamSet before = p;
  auto expectError = [&](const std::string& name, const std::string& text,
                         const std::string& needle) {
    const std::string path = dir + "/" + name;
    std::ofstream(path) << text;
    try {
      p.load(path);
      ADD_FAILURE() << "no error for " << name;
    } catch (const Error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
      EXPECT_NE(msg.find(needle), std::string::npos) << msg;
    }
    EXPECT_EQ(p, before) << name;
  };
  expectError("syntax.json", "{\n \"format\": \"monoscope-params\",\n \"version\": 1,\n oops }",
              "line 4");
  expectError("unknown.json",
              R"({"format":"monoscope-params","version":1,"params":{"alpha_rot":0.1,"bogus":1}})",
              "unknown parameter 'bogus'");
  expectError("range.json",
              R"({"format":"monoscope-params","version":1,"params":{"alpha_rot":0.1,"alpha_side":-2}})",
              "alpha_side");
  expectError("type.json",
              R"({"format":"monoscope-params","version":1,"params":{"motion_model":3}})",
              "motion_model");
  expectError("format.json", R"({"params":{}})", "not a Monoscope parameter file");
  try {
    p.load(dir + "/missing.json");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.json"), std::string::npos);
  }
}

TEST(Params, DocsAreGeneratedFromTheTable) {
  // docs/parameters.md must be exactly what the table generates: the docs cannot drift.
  const auto r = test::runCommand(test::cliPath() + " params --markdown");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const std::string committed = test::readFile(test::sourceDir() + "/docs/parameters.md");
  EXPECT_EQ(committed, r.out)
      << "docs/parameters.md is stale: run 'monoscope-cli params --markdown > docs/parameters.md'";
}
