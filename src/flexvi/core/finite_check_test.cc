#include "flexvi/core/finite_check.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "flexvi/core/error.h"

namespace flexvi {
namespace {

TEST(FiniteCheckTest, RefusesNanAndInfInYamlAndCsv) {
  // OpenCV's YAML spelling, C's printf spelling, and CSV cells.
  for (const char* text : {"fx: .Nan\n", "k: [ 1., -.Inf ]\n", "a,b\n1,nan\n", "x: -nan\n", "inf,2\n",
                           "data: [ 1, 2, Infinity ]\n"}) {
    EXPECT_THROW(RequireNoNonFiniteNumbers("out.yaml", text), Error) << text;
  }
}

TEST(FiniteCheckTest, AcceptsFiniteNumbersNamesAndQuotedText) {
  for (const char* text : {"%YAML:1.0\n---\nfx: 1.25e+03\nk: [ -1.5e-02, 0. ]\n",
                           "status: \"not determined by the data\"\n", "file: 'inf.png'\n",
                           "note: \"nan\"\n", "# inf in a comment\nx: 1\n", "inf: 3\n", "file,rms\nnan_1.png,0.5\n"}) {
    EXPECT_NO_THROW(RequireNoNonFiniteNumbers("out.yaml", text)) << text;
  }
}

TEST(FiniteCheckTest, NamesTheLine) {
  try {
    RequireNoNonFiniteNumbers("cam.yaml", "a: 1\nb: 2\nc: .nan\n");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("line 3"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("cam.yaml"), std::string::npos) << e.what();
  }
}

TEST(FiniteCheckTest, JsonRefusesNonFiniteAndKeepsNull) {
  nlohmann::json j = {{"rms", 0.5}, {"absent", nullptr}, {"v", {1.0, 2.0}}};
  EXPECT_EQ(FiniteJsonText(j), j.dump(1));
  j["v"][1] = std::numeric_limits<double>::quiet_NaN();
  try {
    FiniteJsonText(j);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/v/1"), std::string::npos) << e.what();
  }
  j["v"][1] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(FiniteJsonText(j), Error);
}

}  // namespace
}  // namespace flexvi
