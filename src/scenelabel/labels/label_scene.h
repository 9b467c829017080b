// `scenelabel label`: per-frame labels (FORMATS.md §4) for an integrated, annotated scene.
//
// Reads scene/integrated.ply, scene/trajectory.log, camera_intrinsics.json, annotations.json and
// the dataset's metadata.json; builds the label mesh (object_geometry.h), then labels the chosen
// frames in parallel, one frame per core, and writes <scene>/labels/ staged and renamed into
// place (a failed run keeps the previous labels). Frames whose pose `integrate` could not confirm
// (integrate_report.json) are dropped and listed in labels/label_report.json.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "scenelabel/io/annotations.h"
#include "scenelabel/labels/colour_snap.h"
#include "scenelabel/labels/mask_islands.h"
#include "scenelabel/labels/object_geometry.h"

namespace scenelabel {

struct LabelOptions {
  std::filesystem::path annotations;  // default <scene>/annotations.json
  std::vector<int> frames;            // frame indices (frames.csv) to label; empty = all
  int every = 1;                      // then every n-th of them
  std::filesystem::path mesh;         // default <scene>/scene/integrated.ply
  // Which triangles are which box's (object_geometry.h): kSurface, from the geometry
  // (SurfaceLabelMesh: support surfaces, connectivity, creases and colour decide, the box is a
  // hint); kBox, the smallest box a triangle meets, less the support planes in a shell around it.
  enum class Ownership { kSurface, kBox };
  Ownership ownership = Ownership::kSurface;
  bool remove_support = true;
  bool refine = true;  // re-fuse each box finer (needs the depth frames)
  // The paper's method, for comparison: a triangle is box k's when two of its three vertices are
  // inside it (the smallest box where boxes overlap), whole triangles drawn (not cut at the box
  // faces), no support removal, no re-fusion.
  bool paper_rule = false;
  SupportOptions support;                  // kBox's support planes
  SupportSurfaceOptions support_surfaces;  // kSurface's
  OwnershipOptions reach;                  // kSurface's
  RefineOptions fine;
  // Each frame's object outlines moved onto its colour edges (colour_snap.h; reads and decodes
  // every labelled colour frame; depth-only scenes are left as drawn). band_px 0 turns it off.
  ColourSnapOptions colour_snap;
  // Then each object's specks go to what surrounds them (mask_islands.h; not with paper_rule).
  IslandOptions specks;
  // Frames whose per-frame fitness in integrate_report.json is below this are dropped.
  double min_fitness = 0.5;
  // Labelled pixels where the frame's own depth is nearer than the rendered surface by more than
  // this (metres; 0 = off) are cleared: something is in front that the mesh lacks.
  double depth_check_m = 0.0;
  bool overwrite = true;  // replace an existing labels/ folder

  void Validate() const;  // throws OptionError naming the field
};

struct LabelResult {
  int frames_total = 0;
  int frames_labelled = 0;
  int frames_dropped = 0;
  long long objects = 0;  // (frame, box) entries written
  size_t support_triangles = 0;
  RefineStats refine;
  double seconds_geometry = 0.0;
  double seconds_labels = 0.0;  // wall time of the frame loop
  // Thread time summed over frames, per step (what bounds the frame rate).
  double seconds_label_frames = 0.0;   // rendering and deriving the labels
  double seconds_colour_frames = 0.0;  // reading the colour frames and snapping to them
  bool colour_snapped = false;         // the outlines were snapped (a colour scene, band > 0)
  long long speck_pixels = 0;          // pixels that changed label as specks (mask_islands.h)
  double seconds_write_frames = 0.0;   // encoding PNGs and writing the files
};

LabelResult LabelScene(const std::filesystem::path& scene, const LabelOptions& options);

}  // namespace scenelabel
