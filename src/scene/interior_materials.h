// The generated interiors' light sources, materials and object names.
#pragma once

#include <array>
#include <cmath>

#include "geometry/vec.h"

namespace penumbra::scene::interior {

// ------------------------------------------------------------------ lights
// Luminaires: a 0.6 m LED panel of 3,600 lm emits 10,000 lm/m^2; at about
// 300 lm per radiant watt (white LED light) that is 33 W/m^2, a 4000 K white.
// The sun: a square whose solid angle seen from the building is the solar
// disc's, 6.8e-5 sr, with the exitance that gives a direct irradiance of
// kSunIrradiance at normal incidence (about 100,000 lx at the same 300 lm/W).
const Rgb kPanelExitance{33, 32, 29};
const Rgb kSunIrradiance{340, 330, 310};
constexpr double kSunSolidAngle = 6.8e-5;
constexpr double kMinSunDistance = 200;

// --------------------------------------------------------------- materials
struct MaterialSpec {
  const char* name;
  Rgb reflectance;
  Rgb exitance;
};

enum MaterialId : int {
  kWall,
  kCeilingMaterial,
  kFloorMaterial,
  kLuminaire,
  kHousing,
  kSun,
  kDeskTop,
  kMetal,
  kChairFabric,
  kLaptopBody,
  kLaptopScreen,
  kWood,
  kWhiteboard,
  kBoardFrame,
  kBookFirst,
  kMaterialCount = kBookFirst + 6,
};

// The sun's exitance is filled in by sun_exitance().
const std::array<MaterialSpec, kMaterialCount> kMaterials = {{
    {"wall", {0.72, 0.71, 0.68}, {}},
    {"ceiling", {0.80, 0.80, 0.78}, {}},
    {"floor", {0.22, 0.21, 0.20}, {}},
    {"luminaire", {0.80, 0.80, 0.80}, kPanelExitance},
    {"luminaire_housing", {0.70, 0.70, 0.70}, {}},
    {"sun", {0, 0, 0}, {}},
    {"desk_top", {0.55, 0.42, 0.28}, {}},
    {"metal", {0.30, 0.30, 0.32}, {}},
    {"chair_fabric", {0.12, 0.16, 0.30}, {}},
    {"laptop", {0.35, 0.35, 0.37}, {}},
    {"laptop_screen", {0.03, 0.03, 0.04}, {}},
    {"wood", {0.45, 0.33, 0.22}, {}},
    {"whiteboard", {0.80, 0.80, 0.80}, {}},
    {"board_frame", {0.35, 0.35, 0.36}, {}},
    {"book_red", {0.45, 0.08, 0.07}, {}},
    {"book_green", {0.10, 0.32, 0.14}, {}},
    {"book_blue", {0.08, 0.14, 0.40}, {}},
    {"book_ochre", {0.55, 0.42, 0.10}, {}},
    {"book_cream", {0.70, 0.66, 0.55}, {}},
    {"book_black", {0.08, 0.08, 0.09}, {}},
}};

// Exitance M of a Lambertian square of solid angle w that gives irradiance E
// at normal incidence: E = M w / pi.
inline Rgb sun_exitance() {
  const Rgb m = kSunIrradiance * (kPi / kSunSolidAngle);
  return {std::round(m[0]), std::round(m[1]), std::round(m[2])};  // whole W/m^2
}

// ---------------------------------------------------------------- objects
enum ObjectId : int {
  kFloors,
  kCeilings,
  kWalls,
  kDoors,
  kWindows,
  kLuminaires,
  kDesks,
  kDeskLegs,
  kChairs,
  kChairLegs,
  kLaptops,
  kBookcases,
  kShelves,
  kBooks,
  kBoards,
  kSunObject,
  kObjectCount,
};

const std::array<const char*, kObjectCount> kObjects = {
    "floors", "ceilings",   "walls",   "doors",     "windows", "luminaires", "desks",  "desk_legs",
    "chairs", "chair_legs", "laptops", "bookcases", "shelves", "books",      "boards", "sun"};

// A material's exitance, the sun's included.
inline Rgb exitance_of(int m) { return m == kSun ? sun_exitance() : kMaterials[std::size_t(m)].exitance; }

}  // namespace penumbra::scene::interior
