// Thesis test matrix: the conditions of Chapter 5 (camera 320x240, 5 fps,
// compression 30, colour 100, 5 km/h, lights off unless a table varies them).
#include "activelight/sim/matrix.h"

#include <algorithm>
#include <map>

namespace activelight::sim {

namespace {

Scenario base(unsigned seed)
{
    Scenario s;
    s.surface = Surface::Indoor;
    s.lighting = Lighting::Dark;
    s.seed = seed;
    s.speedKmh = 5.0;
    s.camera = CameraParams{};
    s.obstacle.type = ObstacleType::Box;
    s.obstacle.placement = Placement::Front;
    return s;
}

void addRuns(std::map<std::string, Scenario>& out, Scenario s, const std::string& table)
{
    s.name = s.folderName();
    auto [it, inserted] = out.emplace(s.name, s);
    if (std::find(it->second.tables.begin(), it->second.tables.end(), table) == it->second.tables.end()) {
        it->second.tables.push_back(table);
    }
}

void thesisTables(std::map<std::string, Scenario>& out, unsigned seed)
{
    for (ObstacleType t : {ObstacleType::Box, ObstacleType::Cylinder, ObstacleType::Sphere, ObstacleType::Cone}) {
        Scenario s = base(seed);
        s.obstacle.type = t;
        addRuns(out, s, "5");
    }
    for (ObstacleType t : {ObstacleType::Box, ObstacleType::Wall, ObstacleType::Tree, ObstacleType::Trench,
                           ObstacleType::Downstairs}) {
        Scenario s = base(seed);
        s.obstacle.type = t;
        addRuns(out, s, "6");
    }
    for (Placement p : {Placement::Left, Placement::Right, Placement::Front, Placement::Center, Placement::Near}) {
        Scenario s = base(seed);
        s.obstacle.type = ObstacleType::Cylinder;
        s.obstacle.placement = p;
        addRuns(out, s, "7");
    }
    for (int c : {10, 40, 60, 80, 100}) {
        Scenario s = base(seed);
        s.camera.compression = c;
        addRuns(out, s, "8");
        addRuns(out, s, "12");
        s = base(seed);
        s.camera.colourLevel = c;
        addRuns(out, s, "9");
    }
    for (int w : {320, 640}) {
        Scenario s = base(seed);
        s.camera.width = w;
        s.camera.height = w * 3 / 4;
        addRuns(out, s, "10");
    }
    for (double fps : {5.0, 10.0, 15.0, 30.0}) {
        Scenario s = base(seed);
        s.camera.fps = fps;
        addRuns(out, s, "11");
    }
    for (double v : {2.0, 4.0, 6.0, 8.0, 10.0}) {
        Scenario s = base(seed);
        s.speedKmh = v;
        addRuns(out, s, "13");
    }
    for (Lighting l : {Lighting::Dark, Lighting::Neon}) {
        Scenario s = base(seed);
        s.lighting = l;
        addRuns(out, s, "14");
    }
    for (Lighting l : {Lighting::Dusk, Lighting::Daylight}) {
        Scenario s = base(seed);
        s.surface = Surface::Road;
        s.lighting = l;
        addRuns(out, s, "lighting");
    }
}

void outdoorTables(std::map<std::string, Scenario>& out, unsigned seed)
{
    const Surface outdoor[] = {Surface::Grass, Surface::Road, Surface::MudRock, Surface::Sand};
    for (Surface surf : outdoor) {
        for (double v : {2.0, 4.0, 6.0, 8.0, 10.0}) {
            Scenario s = base(seed);
            s.surface = surf;
            s.obstacle.type = ObstacleType::Cylinder;
            s.speedKmh = v;
            addRuns(out, s, "15");
        }
        for (ObstacleType t : {ObstacleType::Cylinder, ObstacleType::Trench, ObstacleType::Precipice}) {
            Scenario s = base(seed);
            s.surface = surf;
            s.obstacle.type = t;
            addRuns(out, s, "16");
        }
    }
}

void clearRuns(std::map<std::string, Scenario>& out, unsigned seed)
{
    for (Surface surf : {Surface::Indoor, Surface::Road, Surface::Grass, Surface::Sand, Surface::MudRock}) {
        for (Lighting l : {Lighting::Dark, Lighting::Neon, Lighting::Dusk, Lighting::Daylight}) {
            for (double v : {2.0, 4.0, 6.0, 8.0, 10.0}) {
                Scenario s = base(seed);
                s.surface = surf;
                s.lighting = l;
                s.speedKmh = v;
                s.obstacle.type = ObstacleType::None;
                addRuns(out, s, "clear");
            }
        }
    }
}

}  // namespace

std::vector<Scenario> thesisMatrix(int seeds)
{
    std::map<std::string, Scenario> runs;
    for (int k = 1; k <= seeds; ++k) {
        const auto seed = static_cast<unsigned>(k);
        thesisTables(runs, seed);
        outdoorTables(runs, seed);
        clearRuns(runs, seed);
    }
    std::vector<Scenario> out;
    out.reserve(runs.size());
    for (auto& [name, s] : runs) {
        out.push_back(std::move(s));
    }
    return out;
}

}  // namespace activelight::sim
