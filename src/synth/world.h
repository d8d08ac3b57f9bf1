// The synthetic world behind `vprbench synth`: places are horizontal street strips made of background bands
// (sky, a facade split into buildings, ground) and foreground objects (rectangles, ellipses) in z-order;
// every entity has a prototype feature near one of a few class directions. Database views are windows at
// regular offsets along a strip, queries are windows shifted by a fraction of the width (partial overlap),
// so a query's positives are the database windows it overlaps. Aliasing: the sky, ground-tile, common-facade
// and common-object prototypes are shared by all places (places of one "theme" even share the same subset),
// and every view adds transient objects of its own; whole-image descriptors of different places are
// therefore similar, while the unique objects and facades stay place-specific: the situation segment
// retrieval is built for.
//
// Coordinates are full-resolution (DINO input) pixels of a place's strip; a view with offset (x0, y0) sees
// [x0, x0 + W) x [y0, y0 + H).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "synth/options.h"

namespace vpr::synth {

enum class EntityKind : uint8_t { kSky, kGround, kBuilding, kObject };
enum class Shape : uint8_t { kRect, kEllipse };

struct Entity {
  EntityKind kind = EntityKind::kObject;
  int place = 0;
  int proto = 0;  // row of World::protos
  // Objects: bounding box [x0, x1) x [y0, y1); an ellipse is inscribed in it. Buildings: [x0, x1) only.
  Shape shape = Shape::kRect;
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;
  bool Contains(double x, double y) const;
};

struct Place {
  double length = 0;           // strip width (px)
  double y_sky = 0, y_ground = 0;  // sky above y_sky, ground from y_ground down, facade between
  int sky = -1, ground = -1;   // entity ids
  std::vector<int> buildings;  // entity ids, left to right, contiguous
  std::vector<int> objects;    // entity ids in z-order, bottom first
  bool in_database = true;
};

enum class Edge : uint8_t { kNone, kM1, kM2, kM3, kM4, kDupCentroid, kCollinear, kNoPositives };
const char* EdgeName(Edge e);

struct View {
  char split = 'r';      // 'r' database, 'q' query
  int serial = 0;        // generation index within the split: the NNN of the name
  int place = 0;
  int window = 0;        // database window index (queries: the window they are shifted from)
  double x0 = 0, y0 = 0;
  Edge edge = Edge::kNone;
  std::array<int, 2> sign{-1, -1};  // kDupCentroid: the outer / inner rectangle entities
  std::vector<int> transients;      // objects present only in this view (cars, people), below the place's objects
  std::string name;      // @east@north@dataset@rNNN@.jpg
  double east = 0, north = 0;  // parsed back from the name (what a VG reader sees)
};

struct World {
  SynthOptions opts;
  int dim = 0;
  std::vector<double> protos;  // [n_protos, dim], unit rows
  int num_shared_protos = 0;   // rows [0, num_shared_protos) are shared by every place
  std::vector<Entity> entities;
  std::vector<Place> places;   // database places first, then query-only places
  double m_per_px = 0;         // metres per pixel along a strip
  std::vector<View> db, queries;                 // in natural order of their names (cache order)
  std::vector<std::vector<int64_t>> positives;   // per query: db indices within 25 m, sorted
  int num_protos() const { return static_cast<int>(protos.size() / dim); }
  const double* proto(int p) const { return protos.data() + static_cast<size_t>(p) * dim; }
};

// Builds places, entities, prototypes, views, names and the ground truth from opts (checked here).
World BuildWorld(const SynthOptions& opts);

// Entity id at every SAM pixel of a view ([sam_h * sam_w], row-major); the pixel centre is sampled.
std::vector<int> RenderLabels(const World& world, const View& view);
// The same at any raster size (the view is sampled at out_w x out_h pixel centres); RenderLabels is the SAM size.
std::vector<int> RenderLabelsAt(const World& world, const View& view, int out_w, int out_h);
// Entity id at the centre of every feature patch ([grid_h * grid_w], row-major i * w + j).
std::vector<int> PatchEntities(const World& world, const View& view);

// Ground-truth rule (SF-XL / VG, SPEC 3): a database image is a positive iff within `radius` metres.
constexpr double kPositiveRadius = 25.0;
// Fraction of W that maps to kPositiveRadius: database windows at most this far to the side are positives.
constexpr double kPositiveWidthFraction = 0.72;

}  // namespace vpr::synth
