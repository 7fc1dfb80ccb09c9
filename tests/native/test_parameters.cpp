// The parameter table (rilievo/parameters.hpp) is the one place parameters are written: its
// defaults are the structs', every one reads back what is set, its checks refuse what is out of
// range in the words the front ends print, and the CLI offers each one.
#include "cli_run.hpp"

#include <rilievo/parameters.hpp>

#include <gtest/gtest.h>

#include <set>

namespace rilievo {
namespace {

TEST(Parameters, NamesAreUniqueAndEachIsDescribed) {
  std::set<std::pair<std::string, ParameterScope>> names;
  for (const Parameter& p : parameters()) {
    EXPECT_TRUE(names.insert({p.name, p.scope}).second) << p.name;
    EXPECT_FALSE(p.help.empty()) << p.name;
    EXPECT_FALSE(p.what.empty()) << p.name;
    EXPECT_FALSE(p.label.empty()) << p.name;
    EXPECT_EQ(p.kind == ParameterKind::Choice, !p.choices.empty()) << p.name;
  }
  EXPECT_GE(names.size(), 25u);
}

TEST(Parameters, DefaultsAreTheStructsAndReadBackWhatIsSet) {
  for (const Parameter& p : parameters()) {
    SCOPED_TRACE(p.name);
    const ParameterValue fallback = p.default_value();
    EXPECT_NO_THROW(p.check(fallback));
    // Its text is what the CLI shows and parses back to the same value.
    if (!std::holds_alternative<std::monostate>(fallback) && p.kind != ParameterKind::Switch)
      EXPECT_EQ(parse_parameter(p, parameter_text(fallback)), fallback);
    RunParameters run;
    p.set(run, fallback);
    EXPECT_EQ(p.get(run), fallback);
  }
  const Parameter& alpha = parameter("alpha", ParameterScope::Relief);
  EXPECT_EQ(std::get<double>(alpha.default_value()), ReliefParams{}.locate.alpha);
  RunParameters run;
  alpha.set(run, 0.25);
  EXPECT_EQ(run.relief.locate.alpha, 0.25);
}

TEST(Parameters, OutOfRangeIsRefusedNamingTheParameter) {
  for (const Parameter& p : parameters()) {
    if (p.kind != ParameterKind::Number && p.kind != ParameterKind::Integer) continue;
    SCOPED_TRACE(p.name);
    const double below = p.minimum_open ? p.minimum : p.minimum - 1.0;
    if (std::isfinite(below)) {
      const ParameterValue value = p.kind == ParameterKind::Integer ? ParameterValue(static_cast<int>(below))
                                                                     : ParameterValue(below);
      try {
        p.check(value);
        ADD_FAILURE() << "accepted " << parameter_text(value);
      } catch (const InputError& error) {
        EXPECT_EQ(std::string(error.what()).rfind(p.what + " must be", 0), 0u) << error.what();
      }
    }
    if (p.kind == ParameterKind::Number) EXPECT_THROW(p.check(std::nan("")), InputError);
    if (p.unset.empty()) EXPECT_THROW(p.check(std::monostate{}), InputError);
  }
  EXPECT_THROW(parameter("method", ParameterScope::Relief).check(std::string("guess")), InputError);
  EXPECT_THROW(parameter("nonsense", ParameterScope::Relief), InputError);
  EXPECT_THROW(parse_parameter(parameter("beta", ParameterScope::Relief), "lots"), InputError);
  EXPECT_TRUE(std::holds_alternative<std::monostate>(parse_parameter(parameter("beta", ParameterScope::Relief), "auto")));
}

TEST(Parameters, ValidationIsTheTables) {
  ReliefParams params;
  params.attach.groups = 0;
  try {
    validate_params(params);
    FAIL() << "groups 0 accepted";
  } catch (const InputError& error) {
    EXPECT_STREQ(error.what(), "groups m must be in [1, 10000]");
  }
  PrintParams print;
  print.margin_mm = -1.0;
  EXPECT_THROW(validate_print_params(print), InputError);
}

TEST(Parameters, TheCliOffersEachOne) {
  const std::filesystem::path folder = testing::scratch_folder("parameters_help");
  const testing::CliRun help = testing::run_cli("--help > " + (folder / "help.txt").string(), folder / "log.txt");
  ASSERT_EQ(help.exit_code, 0) << help.stderr_text;
  std::ifstream text(folder / "help.txt");
  const std::string printed((std::istreambuf_iterator<char>(text)), {});
  for (const Parameter& p : parameters()) {
    const bool flag = p.kind == ParameterKind::Switch && std::get<bool>(p.default_value());
    EXPECT_NE(printed.find("--" + std::string(flag ? "no-" : "") + p.cli_name()), std::string::npos) << p.name;
  }
}

}  // namespace
}  // namespace rilievo
