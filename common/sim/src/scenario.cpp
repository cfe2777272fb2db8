// Scenario YAML parsing with strict validation (unknown keys and out-of-range
// values are errors naming the key), serialisation and lookup by name.
#include "activelight/sim/scenario.h"

#include "activelight/base/utf8.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>

#ifndef ACTIVELIGHT_SIM_SCENARIO_DIR
#define ACTIVELIGHT_SIM_SCENARIO_DIR ""
#endif

namespace activelight::sim {

namespace {

template <typename E>
struct EnumName {
    E value;
    const char* name;
};

constexpr EnumName<Surface> kSurfaces[] = {{Surface::Indoor, "indoor"},
                                           {Surface::Road, "road"},
                                           {Surface::Grass, "grass"},
                                           {Surface::Sand, "sand"},
                                           {Surface::MudRock, "mud_rock"}};
constexpr EnumName<Lighting> kLightings[] = {{Lighting::Dark, "dark"},
                                             {Lighting::Neon, "neon"},
                                             {Lighting::Dusk, "dusk"},
                                             {Lighting::Daylight, "daylight"}};
constexpr EnumName<ObstacleType> kTypes[] = {
    {ObstacleType::None, "none"},       {ObstacleType::Box, "box"},
    {ObstacleType::Cylinder, "cylinder"}, {ObstacleType::Sphere, "sphere"},
    {ObstacleType::Cone, "cone"},       {ObstacleType::Wall, "wall"},
    {ObstacleType::Tree, "tree"},       {ObstacleType::Trench, "trench"},
    {ObstacleType::Downstairs, "downstairs"}, {ObstacleType::Precipice, "precipice"}};
constexpr EnumName<Placement> kPlacements[] = {{Placement::Front, "front"},
                                               {Placement::Left, "left"},
                                               {Placement::Right, "right"},
                                               {Placement::Center, "center"},
                                               {Placement::Near, "near"}};

template <typename E, size_t N>
const char* nameOf(const EnumName<E> (&table)[N], E v)
{
    for (const auto& e : table) {
        if (e.value == v) {
            return e.name;
        }
    }
    return "?";
}

template <typename E, size_t N>
std::string allowedNames(const EnumName<E> (&table)[N])
{
    std::string out;
    for (const auto& e : table) {
        out += (out.empty() ? "" : ", ") + std::string(e.name);
    }
    return out;
}

// Reads one YAML mapping; every key read is remembered so leftovers are reported.
class MapReader {
public:
    MapReader(const YAML::Node& node, std::string prefix, const std::string& source)
        : node_(node), prefix_(std::move(prefix)), source_(source)
    {
    }

    bool has(const std::string& key) { seen_.insert(key); return node_[key].IsDefined() && !node_[key].IsNull(); }

    Status number(const std::string& key, double lo, double hi, double& out)
    {
        if (!has(key)) {
            return Status::ok();
        }
        double v = 0.0;
        if (!scalarAs(key, v) || !std::isfinite(v) || v < lo || v > hi) {
            return rangeError(key, lo, hi);
        }
        out = v;
        return Status::ok();
    }
    // A number or the word "auto" (leaves `out` empty).
    Status optionalNumber(const std::string& key, double lo, double hi, std::optional<double>& out)
    {
        if (!has(key)) {
            return Status::ok();
        }
        if (node_[key].IsScalar() && node_[key].Scalar() == "auto") {
            out.reset();
            return Status::ok();
        }
        double v = 0.0;
        if (auto s = number(key, lo, hi, v); !s) {
            return Status::error(s.message() + " or \"auto\"");
        }
        out = v;
        return Status::ok();
    }
    Status integer(const std::string& key, long lo, long hi, long& out)
    {
        if (!has(key)) {
            return Status::ok();
        }
        long v = 0;
        if (!scalarAs(key, v) || v < lo || v > hi) {
            return Status::error(where(key) + " must be an integer in [" + std::to_string(lo) + ", " +
                                 std::to_string(hi) + "]");
        }
        out = v;
        return Status::ok();
    }
    Status boolean(const std::string& key, bool& out)
    {
        if (!has(key)) {
            return Status::ok();
        }
        bool v = false;
        if (!scalarAs(key, v)) {
            return Status::error(where(key) + " must be true or false");
        }
        out = v;
        return Status::ok();
    }
    template <typename E, size_t N>
    Status enumeration(const std::string& key, const EnumName<E> (&table)[N], E& out)
    {
        if (!has(key)) {
            return Status::ok();
        }
        std::string text;
        if (scalarAs(key, text)) {
            for (const auto& e : table) {
                if (text == e.name) {
                    out = e.value;
                    return Status::ok();
                }
            }
        }
        return Status::error(where(key) + " must be one of: " + allowedNames(table));
    }
    Status string(const std::string& key, std::string& out)
    {
        if (!has(key)) {
            return Status::ok();
        }
        if (!scalarAs(key, out) || out.empty() || out.size() > 80) {
            return Status::error(where(key) + " must be a text of 1-80 characters");
        }
        return Status::ok();
    }
    Status triple(const std::string& key, double lo, double hi, std::optional<std::array<double, 3>>& out)
    {
        if (!has(key)) {
            return Status::ok();
        }
        const YAML::Node n = node_[key];
        if (n.IsScalar() && n.Scalar() == "auto") {
            out.reset();
            return Status::ok();
        }
        std::array<double, 3> v{};
        bool ok = n.IsSequence() && n.size() == 3;
        for (size_t i = 0; ok && i < 3; ++i) {
            try {
                v[i] = n[i].as<double>();
            } catch (const YAML::Exception&) {
                ok = false;
            }
            ok = ok && std::isfinite(v[i]) && v[i] >= lo && v[i] <= hi;
        }
        if (!ok) {
            std::ostringstream os;
            os << where(key) << " must be a list of 3 numbers in [" << lo << ", " << hi << "] or \"auto\"";
            return Status::error(os.str());
        }
        out = v;
        return Status::ok();
    }
    // Child mapping; absent is an empty mapping.
    Expected<YAML::Node> child(const std::string& key)
    {
        if (!has(key)) {
            return YAML::Node(YAML::NodeType::Map);
        }
        if (!node_[key].IsMap()) {
            return Status::error(where(key) + " must be a mapping of keys");
        }
        return node_[key];
    }
    Status checkUnknown(const std::string& allowedHint) const
    {
        for (auto it = node_.begin(); it != node_.end(); ++it) {
            const std::string k = it->first.as<std::string>();
            if (!seen_.count(k)) {
                return Status::error(where(k) + " is not a known key (allowed: " + allowedHint + ")");
            }
        }
        return Status::ok();
    }
    std::string where(const std::string& key) const { return source_ + ": key '" + prefix_ + key + "'"; }
    std::string allSeen() const
    {
        std::string out;
        for (const auto& k : seen_) {
            out += (out.empty() ? "" : ", ") + k;
        }
        return out;
    }

private:
    template <typename T>
    bool scalarAs(const std::string& key, T& out) const
    {
        const YAML::Node n = node_[key];
        if (!n.IsScalar()) {
            return false;
        }
        try {
            out = n.as<T>();
            return true;
        } catch (const YAML::Exception&) {
            return false;
        }
    }
    Status rangeError(const std::string& key, double lo, double hi) const
    {
        std::ostringstream os;
        os << where(key) << " must be a number in [" << lo << ", " << hi << "]";
        return Status::error(os.str());
    }

    YAML::Node node_;
    std::string prefix_;
    const std::string& source_;
    std::set<std::string> seen_;
};

#define AL_TRY(expr)                 \
    do {                             \
        if (auto s_ = (expr); !s_) { \
            return s_;               \
        }                            \
    } while (false)

Status parseCamera(MapReader& r, CameraParams& c)
{
    if (r.has("resolution")) {
        std::string res;
        AL_TRY(r.string("resolution", res));
        if (res == "320x240" || res == "640x480" || res == "1024x768") {
            c.width = std::stoi(res.substr(0, res.find('x')));
            c.height = std::stoi(res.substr(res.find('x') + 1));
        } else {
            return Status::error(r.where("resolution") + " must be one of: 320x240, 640x480, 1024x768");
        }
    }
    AL_TRY(r.number("fps", 5.0, 30.0, c.fps));
    long v = c.compression;
    AL_TRY(r.integer("compression", 0, 100, v));
    c.compression = static_cast<int>(v);
    v = c.colourLevel;
    AL_TRY(r.integer("colour_level", 0, 100, v));
    c.colourLevel = static_cast<int>(v);
    AL_TRY(r.number("noise", 0.0, 5.0, c.noise));
    AL_TRY(r.boolean("auto_gain", c.autoGain));
    AL_TRY(r.boolean("motion_blur", c.motionBlur));
    return Status::ok();
}

Status parseObstacle(MapReader& r, ObstacleParams& o)
{
    AL_TRY(r.enumeration("type", kTypes, o.type));
    AL_TRY(r.enumeration("placement", kPlacements, o.placement));
    AL_TRY(r.optionalNumber("distance_m", 0.5, 50.0, o.distanceM));
    AL_TRY(r.optionalNumber("lateral_m", -3.0, 3.0, o.lateralM));
    AL_TRY(r.triple("size_m", 0.01, 5.0, o.sizeM));
    AL_TRY(r.triple("colour", 0.0, 1.0, o.colour));
    AL_TRY(r.number("yaw_deg", -90.0, 90.0, o.yawDeg));
    return Status::ok();
}

Status parseRig(MapReader& r, RigParams& g)
{
    AL_TRY(r.number("laser_x_m", -2.0, 2.0, g.laserX));
    AL_TRY(r.number("laser_height_m", 0.2, 3.0, g.laserHeight));
    AL_TRY(r.number("pattern_near_m", 0.5, 8.0, g.patternNear));
    AL_TRY(r.number("pattern_far_m", 0.6, 12.0, g.patternFar));
    AL_TRY(r.number("pattern_width_m", 0.1, 5.0, g.patternWidth));
    long v = g.rows;
    AL_TRY(r.integer("rows", 2, 40, v));
    g.rows = static_cast<int>(v);
    v = g.cols;
    AL_TRY(r.integer("cols", 2, 40, v));
    g.cols = static_cast<int>(v);
    AL_TRY(r.number("camera_x_m", -2.0, 2.0, g.cameraX));
    AL_TRY(r.number("camera_y_m", -1.0, 1.0, g.cameraY));
    AL_TRY(r.number("camera_height_m", 0.1, 3.0, g.cameraHeight));
    AL_TRY(r.optionalNumber("camera_pitch_deg", -10.0, 89.0, g.cameraPitchDeg));
    AL_TRY(r.number("camera_yaw_deg", -30.0, 30.0, g.cameraYawDeg));
    AL_TRY(r.number("camera_roll_deg", -30.0, 30.0, g.cameraRollDeg));
    AL_TRY(r.optionalNumber("hfov_deg", 5.0, 120.0, g.hfovDeg));
    AL_TRY(r.number("k1", -0.5, 0.5, g.k1));
    AL_TRY(r.number("k2", -0.5, 0.5, g.k2));
    AL_TRY(r.number("laser_power_mw", 0.1, 100.0, g.laserPowerMw));
    AL_TRY(r.number("range_m", 2.0, 50.0, g.rangeM));
    if (g.patternFar <= g.patternNear + 0.05) {
        return Status::error(r.where("pattern_far_m") + " must exceed pattern_near_m by more than 0.05 m");
    }
    if (g.laserHeight >= g.patternNear * 3.0) {
        return Status::error(r.where("laser_height_m") + " must be below 3 x pattern_near_m (beams too steep)");
    }
    if (std::abs(g.cameraHeight - g.laserHeight) < 0.02 && std::abs(g.cameraX - g.laserX) < 0.02 &&
        std::abs(g.cameraY) < 0.02) {
        return Status::error(r.where("camera_height_m") +
                             " must differ from the laser position (no baseline, no height signal)");
    }
    return Status::ok();
}

Status parseSection(MapReader& parent, const std::string& key, const std::string& source,
                    const std::function<Status(MapReader&)>& body, const std::string& allowed)
{
    auto node = parent.child(key);
    if (!node) {
        return node.status();
    }
    MapReader r(*node, key + ".", source);
    AL_TRY(body(r));
    return r.checkUnknown(allowed);
}

// Names and table labels go into meta.json and scenario.yaml: UTF-8 text
// without control characters, of a sensible length.
bool isPlainUtf8(const std::string& text)
{
    constexpr std::size_t kMaxBytes = 200;
    return text.size() <= kMaxBytes && isUtf8Text(text);
}

Status parseTop(const YAML::Node& root, const std::string& source, Scenario& s)
{
    MapReader r(root, "", source);
    AL_TRY(r.string("name", s.name));
    if (!isPlainUtf8(s.name)) {
        return Status::error(r.where("name") +
                             " must be UTF-8 text of at most 200 bytes without control characters");
    }
    AL_TRY(r.enumeration("surface", kSurfaces, s.surface));
    AL_TRY(r.enumeration("lighting", kLightings, s.lighting));
    long v = s.seed;
    AL_TRY(r.integer("seed", 0, 2147483647L, v));
    s.seed = static_cast<unsigned>(v);
    AL_TRY(r.optionalNumber("duration_s", 0.2, 600.0, s.durationS));
    v = s.calibrationFrames;
    AL_TRY(r.integer("calibration_frames", 1, 1000, v));
    s.calibrationFrames = static_cast<int>(v);
    AL_TRY(r.number("vibration", 0.0, 5.0, s.vibration));
    AL_TRY(r.number("distractors", 0.0, 50.0, s.distractors));
    if (r.has("tables")) {
        const YAML::Node t = root["tables"];
        if (!t.IsSequence()) {
            return Status::error(r.where("tables") + " must be a list of texts");
        }
        s.tables.clear();
        for (const auto& e : t) {
            if (!e.IsScalar() || !isPlainUtf8(e.Scalar())) {
                return Status::error(r.where("tables") +
                                     " entries must be UTF-8 texts of at most 200 bytes");
            }
            s.tables.push_back(e.Scalar());
        }
    }
    AL_TRY(parseSection(r, "camera", source, [&](MapReader& m) { return parseCamera(m, s.camera); },
                        "resolution, fps, compression, colour_level, noise, auto_gain, motion_blur"));
    AL_TRY(parseSection(
        r, "rover", source,
        [&](MapReader& m) {
            AL_TRY(m.number("speed_kmh", 0.0, 15.0, s.speedKmh));
            return m.number("steering_deg", -30.0, 30.0, s.steeringDeg);
        },
        "speed_kmh, steering_deg"));
    AL_TRY(parseSection(r, "obstacle", source, [&](MapReader& m) { return parseObstacle(m, s.obstacle); },
                        "type, placement, distance_m, lateral_m, size_m, colour, yaw_deg"));
    AL_TRY(parseSection(r, "rig", source, [&](MapReader& m) { return parseRig(m, s.rig); },
                        "laser_x_m, laser_height_m, pattern_near_m, pattern_far_m, pattern_width_m, rows, "
                        "cols, camera_x_m, camera_y_m, camera_height_m, camera_pitch_deg, camera_yaw_deg, "
                        "camera_roll_deg, hfov_deg, k1, k2, laser_power_mw, range_m"));
    if (s.obstacle.type != ObstacleType::None && s.speedKmh <= 0.0 && !s.durationS &&
        (s.obstacle.placement == Placement::Front || s.obstacle.placement == Placement::Left ||
         s.obstacle.placement == Placement::Right)) {
        return Status::error(source + ": key 'duration_s' is required when rover.speed_kmh is 0");
    }
    return r.checkUnknown("name, surface, lighting, seed, duration_s, calibration_frames, vibration, "
                          "distractors, tables, camera, rover, obstacle, rig");
}

std::string fmt(double v)
{
    std::ostringstream os;
    os << v;
    return os.str();
}

// A YAML double-quoted scalar; the parser admits no control characters, so
// only quotes and backslashes need escaping.
std::string yamlQuoted(const std::string& s)
{
    std::string out = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\') {
            out += '\\';
        }
        out += c;
    }
    return out + "\"";
}

std::string jsonString(const std::string& s)
{
    std::string out = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\') {
            out += '\\';
        }
        if (static_cast<unsigned char>(c) >= 0x20) {
            out += c;
        }
    }
    return out + "\"";
}

}  // namespace

const char* toString(Surface s) { return nameOf(kSurfaces, s); }
const char* toString(Lighting l) { return nameOf(kLightings, l); }
const char* toString(ObstacleType t) { return nameOf(kTypes, t); }
const char* toString(Placement p) { return nameOf(kPlacements, p); }

const char* obstacleKind(ObstacleType t)
{
    switch (t) {
    case ObstacleType::None:
        return "none";
    case ObstacleType::Trench:
    case ObstacleType::Downstairs:
    case ObstacleType::Precipice:
        return "negative";
    default:
        return "positive";
    }
}

int Scenario::jpegQuality() const { return std::max(1, 100 - camera.compression); }

std::string Scenario::resolution() const
{
    return std::to_string(camera.width) + "x" + std::to_string(camera.height);
}

std::string Scenario::toMetaJson() const
{
    std::ostringstream os;
    os << "{\"name\": " << jsonString(name) << ", \"surface\": \"" << toString(surface)
       << "\", \"lighting\": \"" << toString(lighting) << "\", \"obstacle\": \"" << toString(obstacle.type)
       << "\", \"kind\": \"" << obstacleKind(obstacle.type) << "\", \"placement\": \""
       << (obstacle.type == ObstacleType::None ? "none" : toString(obstacle.placement))
       << "\", \"speed_kmh\": " << fmt(speedKmh) << ", \"steering_deg\": " << fmt(steeringDeg)
       << ", \"compression\": " << camera.compression << ", \"colour_level\": " << camera.colourLevel
       << ", \"fps\": " << fmt(camera.fps) << ", \"resolution\": \"" << resolution()
       << "\", \"seed\": " << seed << ", \"vibration\": " << fmt(vibration)
       << ", \"distractors\": " << fmt(distractors) << ", \"tables\": [";
    for (size_t i = 0; i < tables.size(); ++i) {
        os << (i ? ", " : "") << jsonString(tables[i]);
    }
    os << "]}";
    return os.str();
}

std::string Scenario::folderName() const
{
    std::ostringstream os;
    os << toString(obstacle.type);
    if (obstacle.type != ObstacleType::None) {
        os << "-" << toString(obstacle.placement);
    }
    os << "_" << toString(surface) << "-" << toString(lighting) << "_" << fmt(speedKmh) << "kmh";
    if (steeringDeg != 0.0) {
        os << "_steer" << fmt(steeringDeg);
    }
    os << "_c" << camera.compression << "_col" << camera.colourLevel << "_" << fmt(camera.fps) << "fps_"
       << resolution();
    if (vibration != 1.0) {
        os << "_vib" << fmt(vibration);
    }
    os << "_s" << seed;
    return os.str();
}

Expected<Scenario> parseScenario(const std::string& yamlText, const std::string& source)
{
    YAML::Node root;
    try {
        root = YAML::Load(yamlText);
    } catch (const YAML::Exception& e) {
        return Status::error(source + ": not valid YAML: " + e.what());
    }
    if (root.IsNull()) {
        root = YAML::Node(YAML::NodeType::Map);
    }
    if (!root.IsMap()) {
        return Status::error(source + ": a scenario must be a YAML mapping of keys");
    }
    Scenario s;
    try {
        if (auto st = parseTop(root, source, s); !st) {
            return st;
        }
    } catch (const YAML::Exception& e) {
        return Status::error(source + ": " + e.what());
    }
    return s;
}

Expected<Scenario> loadScenario(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        return Status::error(path + ": cannot open scenario file");
    }
    constexpr std::streamsize kMaxBytes = 1 << 20;  // scenario files are small; bound the read
    std::string text(static_cast<size_t>(kMaxBytes) + 1, '\0');
    in.read(text.data(), kMaxBytes + 1);
    text.resize(static_cast<size_t>(in.gcount()));
    if (static_cast<std::streamsize>(text.size()) > kMaxBytes) {
        return Status::error(path + ": scenario file larger than 1 MiB");
    }
    auto s = parseScenario(text, path);
    if (s && s->name == "scenario") {
        s->name = std::filesystem::path(path).stem().string();
    }
    return s;
}

std::string scenarioToYaml(const Scenario& s)
{
    auto opt = [](const std::optional<double>& v) { return v ? fmt(*v) : std::string("auto"); };
    auto tri = [](const std::optional<std::array<double, 3>>& v) {
        return v ? "[" + fmt((*v)[0]) + ", " + fmt((*v)[1]) + ", " + fmt((*v)[2]) + "]" : std::string("auto");
    };
    std::ostringstream os;
    os << "name: " << yamlQuoted(s.name) << "\nsurface: " << toString(s.surface) << "\nlighting: " << toString(s.lighting)
       << "\nseed: " << s.seed << "\nduration_s: " << opt(s.durationS)
       << "\ncalibration_frames: " << s.calibrationFrames << "\nvibration: " << fmt(s.vibration)
       << "\ndistractors: " << fmt(s.distractors) << "\ntables: [";
    for (size_t i = 0; i < s.tables.size(); ++i) {
        os << (i ? ", " : "") << yamlQuoted(s.tables[i]);
    }
    const auto& c = s.camera;
    os << "]\ncamera:\n  resolution: " << s.resolution() << "\n  fps: " << fmt(c.fps)
       << "\n  compression: " << c.compression << "\n  colour_level: " << c.colourLevel
       << "\n  noise: " << fmt(c.noise) << "\n  auto_gain: " << (c.autoGain ? "true" : "false")
       << "\n  motion_blur: " << (c.motionBlur ? "true" : "false") << "\nrover:\n  speed_kmh: " << fmt(s.speedKmh)
       << "\n  steering_deg: " << fmt(s.steeringDeg) << "\nobstacle:\n  type: " << toString(s.obstacle.type)
       << "\n  placement: " << toString(s.obstacle.placement) << "\n  distance_m: " << opt(s.obstacle.distanceM)
       << "\n  lateral_m: " << opt(s.obstacle.lateralM) << "\n  size_m: " << tri(s.obstacle.sizeM)
       << "\n  colour: " << tri(s.obstacle.colour) << "\n  yaw_deg: " << fmt(s.obstacle.yawDeg);
    const auto& g = s.rig;
    os << "\nrig:\n  laser_x_m: " << fmt(g.laserX) << "\n  laser_height_m: " << fmt(g.laserHeight)
       << "\n  pattern_near_m: " << fmt(g.patternNear) << "\n  pattern_far_m: " << fmt(g.patternFar)
       << "\n  pattern_width_m: " << fmt(g.patternWidth) << "\n  rows: " << g.rows << "\n  cols: " << g.cols
       << "\n  camera_x_m: " << fmt(g.cameraX) << "\n  camera_y_m: " << fmt(g.cameraY)
       << "\n  camera_height_m: " << fmt(g.cameraHeight) << "\n  camera_pitch_deg: " << opt(g.cameraPitchDeg)
       << "\n  camera_yaw_deg: " << fmt(g.cameraYawDeg) << "\n  camera_roll_deg: " << fmt(g.cameraRollDeg)
       << "\n  hfov_deg: " << opt(g.hfovDeg) << "\n  k1: " << fmt(g.k1) << "\n  k2: " << fmt(g.k2)
       << "\n  laser_power_mw: " << fmt(g.laserPowerMw) << "\n  range_m: " << fmt(g.rangeM) << "\n";
    return os.str();
}

Expected<std::string> findScenarioFile(const std::string& nameOrPath)
{
    namespace fs = std::filesystem;
    std::error_code ec;
    if (fs::is_regular_file(nameOrPath, ec)) {
        return nameOrPath;
    }
    std::vector<std::string> dirs;
    if (const char* env = std::getenv("ACTIVELIGHT_SCENARIO_PATH")) {
        std::stringstream ss(env);
        std::string d;
        while (std::getline(ss, d, ':')) {
            if (!d.empty()) {
                dirs.push_back(d);
            }
        }
    }
    std::error_code ec2;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec2);
    if (!ec2) {
        dirs.push_back((exe.parent_path() / "../share/activelight/scenarios").string());
        dirs.push_back((exe.parent_path() / "../resources/scenarios").string());
    }
    dirs.emplace_back(ACTIVELIGHT_SIM_SCENARIO_DIR);
    const std::string file = nameOrPath.ends_with(".yaml") ? nameOrPath : nameOrPath + ".yaml";
    std::string searched;
    for (const auto& d : dirs) {
        if (d.empty()) {
            continue;
        }
        const fs::path p = fs::path(d) / file;
        if (fs::is_regular_file(p, ec)) {
            return p.string();
        }
        searched += (searched.empty() ? "" : ", ") + d;
    }
    return Status::error("scenario '" + nameOrPath + "': no such file, and no " + file +
                         " in ACTIVELIGHT_SCENARIO_PATH or resources/scenarios (searched: " + searched + ")");
}

}  // namespace activelight::sim
