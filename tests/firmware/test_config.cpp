// The config: defaults, overrides, and a table of bad configs, each with the one line it gives.
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "firmware/config.hpp"

using namespace ftd;
using namespace ftd::firmware;

namespace {

// A folder with the three files a config must name.
class ConfigTest : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = ::testing::TempDir() + "ftd_config_test";
        std::string cmd = "mkdir -p " + dir_;
        ASSERT_EQ(std::system(cmd.c_str()), 0);
        for (const char *f : {"m.ftd", "t.jpg", "lm.dat"}) std::ofstream(dir_ + "/" + f) << "x";
    }
    std::string base() const {
        return R"({"avatar": {"model": "m.ftd", "target": "t.jpg"},
                   "tracker": {"landmarks": "lm.dat"}})";
    }
    Result<Config> parse(const std::string &text, std::vector<std::string> o = {}) {
        return parseConfig(text, o, dir_, "test.json");
    }
    std::string dir_;
};

TEST_F(ConfigTest, DefaultsAndRelativePaths) {
    auto c = parse(base());
    ASSERT_TRUE(c) << c.error().message;
    EXPECT_EQ(c->source.uri, "auto");
    EXPECT_EQ(c->tracker.redetectEvery, 5);
    EXPECT_EQ(c->http.bind, "127.0.0.1");
    EXPECT_EQ(c->http.port, 8080);
    EXPECT_EQ(c->pipeline.queueDepth, 2);
    EXPECT_DOUBLE_EQ(c->avatar.easeSeconds, 0.5);
    EXPECT_EQ(c->avatar.model, dir_ + "/m.ftd");
    // The kiosk's head motion is on by default: roll, yaw and pitch.
    EXPECT_DOUBLE_EQ(c->avatar.headRollDegrees, 12);
    EXPECT_DOUBLE_EQ(c->avatar.headYawDegrees, 15);
    EXPECT_DOUBLE_EQ(c->avatar.headPitchDegrees, 10);
    // ... and so are the response gains, and the head pose's perspective for a 60-degree camera.
    EXPECT_TRUE(c->avatar.response);
    EXPECT_EQ(c->avatar.mouthUnits, "face");  // the visitor's mouth by the faces' sizes
    EXPECT_EQ(c->avatar.lidUnits, "face");    // ... and the lids of narrower-eyed portraits
    EXPECT_EQ(c->avatar.browUnits, "face");   // ... and the brows
    EXPECT_DOUBLE_EQ(c->tracker.fovDegrees, 60);
    auto off = parse(base(), {"avatar.head_yaw_degrees=0", "avatar.head_pitch_degrees=4.5", "avatar.response=false",
                              "tracker.fov_degrees=0", "avatar.mouth_units=mns",
                              "avatar.lid_units=irisd", "avatar.brow_units=ens"});
    ASSERT_TRUE(off) << off.error().message;
    EXPECT_DOUBLE_EQ(off->avatar.headYawDegrees, 0);
    EXPECT_DOUBLE_EQ(off->avatar.headPitchDegrees, 4.5);
    EXPECT_FALSE(off->avatar.response);
    EXPECT_EQ(off->avatar.mouthUnits, "mns");
    EXPECT_EQ(off->avatar.lidUnits, "irisd");
    EXPECT_EQ(off->avatar.browUnits, "ens");
    EXPECT_DOUBLE_EQ(off->tracker.fovDegrees, 0);
}

TEST_F(ConfigTest, OverridesWinAndAreChecked) {
    auto c = parse(base(), {"tracker.redetect_every=9", "source.uri=replay:x.mp4", "http.preview=false"});
    ASSERT_TRUE(c) << c.error().message;
    EXPECT_EQ(c->tracker.redetectEvery, 9);
    EXPECT_EQ(c->source.uri, "replay:x.mp4");
    EXPECT_FALSE(c->http.preview);
    auto bad = parse(base(), {"tracker.redetect_every=-3"});
    ASSERT_FALSE(bad);
    EXPECT_EQ(bad.error().message, "config: tracker.redetect_every: expected an integer >= 1, got -3");
}

TEST_F(ConfigTest, RelativePathsOnTheCommandLineMeanTheCurrentFolder) {
    // In the file: relative to the file's folder. Given as overrides: as given (the shell's
    // folder), like any command's arguments.
    const std::string here = ::testing::TempDir() + "ftd_config_cwd_model.ftd";
    std::ofstream(here) << "x";
    const std::string rel = std::filesystem::relative(here).string();
    auto c = parse(base(), {"avatar.model=" + rel, "output.fap=out/run.fap",
                            R"(output.video="clip.mp4")"});
    ASSERT_TRUE(c) << c.error().message;
    EXPECT_EQ(c->avatar.model, rel);
    EXPECT_EQ(c->output.fap, "out/run.fap");
    EXPECT_EQ(c->output.video, "clip.mp4");
    EXPECT_EQ(c->avatar.target, dir_ + "/t.jpg");
    auto f = parse(R"({"avatar": {"model": "m.ftd", "target": "t.jpg"}, "tracker": {"landmarks": "lm.dat"},
                       "output": {"fap": "rec.fap"}})");
    ASSERT_TRUE(f) << f.error().message;
    EXPECT_EQ(f->output.fap, dir_ + "/rec.fap");
}

struct BadCase {
    const char *name;
    std::string json;   // merged over the base
    std::string message;
};

TEST_F(ConfigTest, EachBadConfigGivesItsLine) {
    const std::string files = R"("avatar": {"model": "m.ftd", "target": "t.jpg"}, "tracker": {"landmarks": "lm.dat")";
    const BadCase cases[] = {
        {"unknown section", "{" + files + "}, \"camera\": {}}",
         "config: camera: unknown key"},
        {"unknown key", R"({"avatar": {"model": "m.ftd", "target": "t.jpg"}, "tracker": {"landmarks": "lm.dat", "redetect": 3}})",
         "config: tracker.redetect: unknown key"},
        {"negative", R"({"avatar": {"model": "m.ftd", "target": "t.jpg"}, "tracker": {"landmarks": "lm.dat", "redetect_every": -3}})",
         "config: tracker.redetect_every: expected an integer >= 1, got -3"},
        {"wrong type", "{" + files + R"(}, "http": {"port": "8080"}})",
         "config: http.port: expected an integer in [0, 65535], got \"8080\""},
        {"float for int", "{" + files + R"(}, "pipeline": {"queue_depth": 2.5}})",
         "config: pipeline.queue_depth: expected an integer in [1, 16], got 2.5"},
        {"out of range", "{" + files + R"(}, "http": {"port": 70000}})",
         "config: http.port: expected an integer in [0, 65535], got 70000"},
        {"bool", "{" + files + R"(}, "http": {"enabled": "yes"}})",
         "config: http.enabled: expected true or false, got \"yes\""},
        {"choice", "{" + files + R"(, "pick": "left"}})",
         "config: tracker.pick: expected one of largest, central, got \"left\""},
        {"number range", R"({"avatar": {"model": "m.ftd", "target": "t.jpg", "ease_seconds": -1}, "tracker": {"landmarks": "lm.dat"}})",
         "config: avatar.ease_seconds: expected a number in [0, 10], got -1"},
        {"head yaw range", R"({"avatar": {"model": "m.ftd", "target": "t.jpg", "head_yaw_degrees": 31}, "tracker": {"landmarks": "lm.dat"}})",
         "config: avatar.head_yaw_degrees: expected a number in [0, 30], got 31"},
        {"response not a boolean", R"({"avatar": {"model": "m.ftd", "target": "t.jpg", "response": "auto"}, "tracker": {"landmarks": "lm.dat"}})",
         "config: avatar.response: expected true or false, got \"auto\""},
        {"mouth units unknown", R"({"avatar": {"model": "m.ftd", "target": "t.jpg", "mouth_units": "ies"}, "tracker": {"landmarks": "lm.dat"}})",
         "config: avatar.mouth_units: expected one of face, mns, got \"ies\""},
        {"lid units unknown", R"({"avatar": {"model": "m.ftd", "target": "t.jpg", "lid_units": "iod"}, "tracker": {"landmarks": "lm.dat"}})",
         "config: avatar.lid_units: expected one of face, irisd, got \"iod\""},
        {"brow units unknown", R"({"avatar": {"model": "m.ftd", "target": "t.jpg", "brow_units": "es"}, "tracker": {"landmarks": "lm.dat"}})",
         "config: avatar.brow_units: expected one of face, ens, got \"es\""},
        {"field of view range", R"({"avatar": {"model": "m.ftd", "target": "t.jpg"}, "tracker": {"landmarks": "lm.dat", "fov_degrees": 180}})",
         "config: tracker.fov_degrees: expected a number in [0, 179], got 180"},
        {"head pitch range", R"({"avatar": {"model": "m.ftd", "target": "t.jpg", "head_pitch_degrees": -1}, "tracker": {"landmarks": "lm.dat"}})",
         "config: avatar.head_pitch_degrees: expected a number in [0, 30], got -1"},
        {"missing model file", R"({"avatar": {"model": "nope.ftd", "target": "t.jpg"}, "tracker": {"landmarks": "lm.dat"}})",
         "config: avatar.model: no such file: " + dir_ + "/nope.ftd"},
        {"model not given", R"({"avatar": {"target": "t.jpg"}, "tracker": {"landmarks": "lm.dat"}})",
         "config: avatar.model: required (a file path)"},
        {"section not an object", "{" + files + R"(}, "http": 3})",
         "config: http: expected an object, got 3"},
        {"retry order", "{" + files + R"(}, "source": {"retry_initial_ms": 500, "retry_max_ms": 100}})",
         "config: source.retry_max_ms: expected at least source.retry_initial_ms (500), got 100"},
        {"udp", "{" + files + R"(}, "output": {"udp": "localhost"}})",
         "config: output.udp: expected HOST:PORT, got \"localhost\""},
        {"source uri", "{" + files + R"(}, "source": {"uri": "v4l2:/dev/video0?fps=abc"}})",
         "config: source.uri: v4l2:/dev/video0?fps=abc: 'fps' expects a number, got 'abc'"},
        {"udp source", "{" + files + R"(}, "source": {"uri": "udp:host:port"}})",
         "config: source.uri: udp:host:port: expected [HOST:]PORT, got 'host:port'"},
        {"udp source port", "{" + files + R"(}, "source": {"uri": "udp:70000"}})",
         "config: source.uri: udp:70000: expected [HOST:]PORT, got '70000'"},
        {"log level", "{" + files + R"(}, "log_level": "loud"})",
         "config: log_level: expected one of debug, info, warn, error, got \"loud\""},
        {"top level", "[1, 2]", "config: test.json: expected a JSON object at the top, got [1,2]"},
    };
    for (const BadCase &c : cases) {
        SCOPED_TRACE(c.name);
        auto r = parse(c.json);
        ASSERT_FALSE(r) << c.json;
        EXPECT_EQ(r.error().message, c.message);
        EXPECT_EQ(r.error().message.find('\n'), std::string::npos);
    }
}

TEST_F(ConfigTest, MalformedJsonNamesTheFile) {
    auto r = parse("{\"http\": {\"port\": 80,}}");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::ParseError);
    EXPECT_EQ(r.error().message.rfind("config: test.json: parse error at line 1", 0), 0u)
        << r.error().message;
}

TEST_F(ConfigTest, BadOverrideSyntax) {
    auto r = parse(base(), {"redetect_every=3"});  // a top-level key that does not exist
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().message, "config: redetect_every: unknown key");
    for (const char *o : {"tracker.redetect_every", "=3"}) {
        auto n = parse(base(), {o});
        ASSERT_FALSE(n) << o;
        EXPECT_EQ(n.error().message, std::string("config: ") + o +
                                         ": an override is SECTION.KEY=VALUE (or a top-level "
                                         "KEY=VALUE: log_level, status_log_level)");
    }
}

TEST_F(ConfigTest, TopLevelKeysTakeOverridesToo) {
    // `--set log_level=debug`, as a journal user types it.
    auto c = parse(base(), {"log_level=debug", "status_log_level=info"});
    ASSERT_TRUE(c) << c.error().message;
    EXPECT_EQ(c->logLevel, "debug");
    EXPECT_EQ(c->statusLogLevel, "info");
    EXPECT_EQ(parse(base())->statusLogLevel, "debug");  // the 10 s status line: debug by default
    auto bad = parse(base(), {"log_level=loud"});
    ASSERT_FALSE(bad);
    EXPECT_EQ(bad.error().message, "config: log_level: expected one of debug, info, warn, error, got \"loud\"");
    auto status = parse(base(), {"status_log_level=warn"});
    ASSERT_FALSE(status);
    EXPECT_EQ(status.error().message, "config: status_log_level: expected one of debug, info, got \"warn\"");
}

TEST(ConfigFile, MissingFile) {
    auto r = loadConfig("/nonexistent/ftd.json", {});
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().message.rfind("config: /nonexistent/ftd.json: cannot read", 0), 0u);
}

TEST(ConfigFile, TheShippedDefaultsAreValidApartFromTheirFiles) {
    // config/ftd-puppet.json names the installed paths; with the files swapped for test ones
    // (the overrides), it parses: every key in it is known and in range.
    auto text = std::ifstream(FTD_CONFIG_DIR "/ftd-puppet.json");
    ASSERT_TRUE(text);
    std::string s((std::istreambuf_iterator<char>(text)), std::istreambuf_iterator<char>());
    const std::string dir = ::testing::TempDir();
    std::ofstream(dir + "/a.ftd") << "x";
    std::ofstream(dir + "/a.jpg") << "x";
    auto r = parseConfig(s, {"avatar.model=" + dir + "/a.ftd", "avatar.target=" + dir + "/a.jpg",
                             "tracker.landmarks=" + dir + "/a.ftd"},
                         "", "ftd-puppet.json");
    ASSERT_TRUE(r) << r.error().message;
}

}  // namespace

// Both used to throw out of parseConfig (std::terminate in the daemon) instead of giving the
// one-line error; inputs in tests/fuzz/regressions/config/. The first was found by the config
// fuzz target, the second by reading the code while fixing the first.
TEST_F(ConfigTest, OverrideBytesThatAreNotUtf8) {
    auto c = parse(base(), {"http.port=\x92"});
    ASSERT_FALSE(c);
    EXPECT_EQ(c.error().message,
              "config: http.port: expected an integer in [0, 65535], got \"\xef\xbf\xbd\"");
    c = parse(base(), {"avatar.method=g\xe9om\xc3"});  // U+FFFD for each bad byte
    ASSERT_FALSE(c);
    EXPECT_EQ(c.error().message, "config: avatar.method: expected one of ftd, geometry, got "
                                 "\"g\xef\xbf\xbdom\xef\xbf\xbd\"");
}

TEST_F(ConfigTest, NumbersTooLargeForADouble) {
    auto c = parse(R"({"tracker": {"search_width": 1e999}})");
    ASSERT_FALSE(c);
    EXPECT_EQ(c.error().code, ErrorCode::ParseError);
    EXPECT_EQ(c.error().message.rfind("config: test.json: number overflow parsing '1e999'", 0), 0u)
        << c.error().message;
    auto o = parse(base(), {"http.port=1e999"});  // not a JSON number: a string, then checked
    ASSERT_FALSE(o);
    EXPECT_EQ(o.error().message,
              "config: http.port: expected an integer in [0, 65535], got \"1e999\"");
}

TEST_F(ConfigTest, LongValuesAreCutOnACharacterBoundary) {
    const std::string e = "\xc3\xa9";  // é, two bytes
    std::string value;
    for (int i = 0; i < 40; ++i) value += e;
    auto c = parse(base(), {"avatar.method=" + value});
    ASSERT_FALSE(c);
    const std::string &m = c.error().message;
    const std::string tail = m.substr(m.find("got ") + 4);
    // "\"" + 28 whole characters (56 bytes) then "..." : never half of one.
    EXPECT_EQ(tail, "\"" + value.substr(0, 56) + "...");
}

namespace {

class ConfigInputTest : public ConfigTest {};

// nlohmann keeps the last of two equal keys: a config with avatar.model twice ran on the
// second without a word.
TEST_F(ConfigInputTest, ADuplicateKeyIsAnErrorNamingIt) {
    auto r = parse(R"({"avatar": {"model": "m.ftd", "target": "t.jpg", "model": "other.ftd"},
                       "tracker": {"landmarks": "lm.dat"}})");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().message, "config: avatar.model: duplicate key (each key once)");
    auto top = parse(R"({"avatar": {"model": "m.ftd", "target": "t.jpg"}, "tracker": {"landmarks": "lm.dat"},
                         "log_level": "info", "log_level": "debug"})");
    ASSERT_FALSE(top);
    EXPECT_EQ(top.error().message, "config: log_level: duplicate key (each key once)");
    // The same key in two sections is two keys.
    auto fine = parse(R"({"avatar": {"model": "m.ftd", "target": "t.jpg"}, "tracker": {"landmarks": "lm.dat"},
                          "source": {"uri": "auto"}, "output": {"video": ""}})");
    EXPECT_TRUE(fine) << fine.error().message;
}

// "m.ftd\u0000.bak" named m.ftd to every system call: the check and the load read another file
// than the config says.
TEST_F(ConfigInputTest, ANulInAStringIsAnError) {
    auto r = parse(R"({"avatar": {"model": "m.ftd\u0000.bak", "target": "t.jpg"}, "tracker": {"landmarks": "lm.dat"}})");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().message.rfind("config: avatar.model: expected a string without NUL (\\u0000), got ", 0), 0u)
        << r.error().message;
    auto o = parse(base(), {R"(avatar.target="t.jpg\u0000x")"});
    ASSERT_FALSE(o);
    EXPECT_EQ(o.error().message.rfind("config: avatar.target: expected a string without NUL", 0), 0u);
}

// A 10 MB unknown key gave a 10 MB error line.
TEST_F(ConfigInputTest, EchoedInputIsCappedAndControlBytesAreShown) {
    const std::string huge(10 << 20, 'k');
    auto r = parse(R"({"avatar": {"model": "m.ftd", "target": "t.jpg"}, "tracker": {"landmarks": "lm.dat", ")" +
                   huge + R"(": 1}})");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().message, "config: tracker." + std::string(72, 'k') + "...: unknown key");
    auto o = parse(base(), {"tracker." + huge + "=1"});
    ASSERT_FALSE(o);
    EXPECT_LT(o.error().message.size(), 200u);
    auto nl = parse(R"({"avatar": {"model": "m.ftd", "target": "t.jpg"}, "tracker": {"landmarks": "lm.dat", "a\nb": 1}})");
    ASSERT_FALSE(nl);
    EXPECT_EQ(nl.error().message, "config: tracker.a\\x0Ab: unknown key");
    auto bad = parse("{\"http\": " + huge + "x}");  // the parser's own message quotes the token
    ASSERT_FALSE(bad);
    EXPECT_LT(bad.error().message.size(), 300u) << bad.error().message.substr(0, 300);
}

}  // namespace
