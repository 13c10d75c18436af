#include "io/json.h"

#include <gtest/gtest.h>

#include <cmath>

namespace powderflow::io {
namespace {

TEST(Json, RoundTripsNestedValues) {
  Json doc;
  doc["name"] = "run \"a\"\n";
  doc["n"] = std::int64_t{1234567890123};
  doc["x"] = 0.1;
  doc["missing"] = std::nan("");
  doc["flags"].push_back(true);
  doc["flags"].push_back(Json());
  doc["nested"]["mean"] = -2.5e-7;
  const Json back = Json::parse(doc.dump(), "doc");
  EXPECT_EQ(back.find("name")->as_string(), "run \"a\"\n");
  EXPECT_EQ(back.find("n")->as_number(), 1234567890123.0);
  EXPECT_EQ(back.find("x")->as_number(), 0.1);  // shortest round-trip digits
  EXPECT_TRUE(back.find("missing")->is_null());
  EXPECT_EQ(back.find("flags")->as_array().size(), 2u);
  EXPECT_TRUE(back.find("flags")->as_array()[0].is_bool());
  EXPECT_TRUE(back.find("flags")->as_array()[0].as_bool());
  EXPECT_THROW(back.find("x")->as_bool(), std::runtime_error);
  EXPECT_EQ(back.find("nested")->find("mean")->as_number(), -2.5e-7);
  EXPECT_EQ(back.dump(), doc.dump());  // NaN was written as null, so the texts agree
}

TEST(Json, ErrorsNameSourceAndLine) {
  try {
    Json::parse("{\n  \"a\": 1,\n  \"b\": ]\n}", "summary.json");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("summary.json:3:", 0), 0u) << e.what();
  }
  EXPECT_THROW(Json::parse("{\"a\": 1} x", "s"), std::runtime_error);
  EXPECT_THROW(Json::parse("\"open", "s"), std::runtime_error);
  EXPECT_THROW(Json::parse("1", "s").as_string(), std::runtime_error);
}

}  // namespace
}  // namespace powderflow::io
