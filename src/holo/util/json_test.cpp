#include "holo/util/json.h"

#include <gtest/gtest.h>

#include <string>

#include "holo/util/error.h"

namespace holo {
namespace {

TEST(Json, NestedPathsKeepOrderAndEscape) {
    Json root = Json::MakeObject();
    SetPath(root, "render.10000.splat.milliseconds", 1.5);
    SetPath(root, "render.10000.total.milliseconds", 2.0);
    root["name"] = "a \"b\"\n";
    root["list"].Push(1);
    root["list"].Push(true);
    EXPECT_EQ(root.Dump(0),
              R"({"render":{"10000":{"splat":{"milliseconds":1.5},"total":{"milliseconds":2}}},"name":"a \"b\"\n","list":[1,true]})");
}

// Parse reads back what Dump writes (the same text again), and refuses malformed text with
// an InputError naming the source and the offset.
TEST(Json, ParseRoundTripsAndRefusesMalformedText) {
    const std::string text =
        R"({"a":[1,-2.5,3e-7,true,false,null],"b":{"c":"x\"y\n\u00e9"},"d":[],"e":{},"f":12345678901234567890})";
    const Json parsed = Json::Parse(text, "t.json");
    EXPECT_EQ(parsed.Find("a")->Items().size(), 6u);
    EXPECT_DOUBLE_EQ(parsed.Find("a")->Items()[1].AsDouble(), -2.5);
    EXPECT_EQ(parsed.Find("b")->Find("c")->AsString(), "x\"y\n\xc3\xa9");
    EXPECT_DOUBLE_EQ(parsed.Find("f")->AsDouble(), 12345678901234567890.0);
    EXPECT_EQ(Json::Parse(parsed.Dump(0), "again").Dump(0), parsed.Dump(0));
    for (const char* bad : {"", "{", "[1,]", "{\"a\" 1}", "01", "1.", "\"\\q\"", "[1] 2", "nul", "\"a\nb\"",
                            "1e999"}) {
        try {
            Json::Parse(bad, "bad.json");
            ADD_FAILURE() << "accepted: " << bad;
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find("bad.json: offset"), std::string::npos) << e.what();
        }
    }
    std::string deep(100, '[');
    EXPECT_THROW(Json::Parse(deep, "deep.json"), InputError);
}

}  // namespace
}  // namespace holo
