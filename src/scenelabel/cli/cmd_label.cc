#include <cstdio>
#include <memory>
#include <string>

#include "scenelabel/cli/commands.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/labels/label_scene.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/log.h"

namespace scenelabel::cli {
namespace fs = std::filesystem;

namespace {

// The options of surface ownership (segment/ownership.h).
void AddOwnershipOptions(CLI::App* cmd, LabelOptions* o, std::string* ownership) {
  cmd->add_option("--ownership", *ownership,
                  "Which surfaces are which box's: surface (from the geometry: support surfaces, "
                  "connectivity, creases, colour; labels may reach a little beyond the box) or "
                  "box (the smallest box a triangle meets, less support planes around it)")
      ->check(CLI::IsMember({"surface", "box"}))
      ->capture_default_str();
  cmd->add_option("--reach", o->reach.reach_min_m,
                  "Surface ownership: how far beyond its box an object's surface may be taken, "
                  "per side, at least (metres)")
      ->capture_default_str();
  cmd->add_option("--reach-fraction", o->reach.reach_fraction,
                  "Surface ownership: the reach per side as a fraction of the box's size along "
                  "that axis (plus how far a 10-degree turn moves its ends), when above --reach")
      ->capture_default_str();
  cmd->add_option("--reach-max", o->reach.reach_max_m,
                  "Surface ownership: the reach per side at most (metres)")
      ->capture_default_str();
  cmd->add_option("--crease-weight", o->reach.concave_weight,
                  "Surface ownership: how much more a step across an inward fold (where objects "
                  "meet) costs than a flat one")
      ->capture_default_str();
  cmd->add_option("--colour-weight", o->reach.colour_weight,
                  "Surface ownership: how much more a step across a colour edge costs, per unit "
                  "of RGB difference")
      ->capture_default_str();
  cmd->add_option("--segment-inside", o->reach.segment_inside_fraction,
                  "Surface ownership: a box seeds no scene segment (the surface split at its "
                  "creases) that has less than this share of its area outside the other boxes "
                  "inside it and is a small part of what it holds (0 = off)")
      ->capture_default_str();
  cmd->add_option("--segment-level", o->reach.segment_level,
                  "Surface ownership: the merge level of the scene segments --segment-inside "
                  "looks at")
      ->capture_default_str();
}

// The options of the per-box re-fusion (labels/object_geometry.h).
void AddRefineOptions(CLI::App* cmd, RefineOptions* fine, bool* no_refine) {
  AddEdgeFilterOption(cmd, &fine->edge_filter);  // in the re-fusion
  cmd->add_flag("--no-refine", *no_refine,
                "Label with the scene mesh as fused, without re-fusing each box finer");
  cmd->add_option("--fine-voxel", fine->voxel_size, "Voxel size of the per-box re-fusion, metres")
      ->capture_default_str();
  cmd->add_option("--fine-behind", fine->behind_voxels,
                  "How far behind a surface the re-fusion still updates, fine voxels (0: the "
                  "truncation, 4)")
      ->capture_default_str();
  cmd->add_option("--fine-thin-behind", fine->thin_behind_voxels,
                  "The same for boxes thinner than twice the truncation distance (0: as "
                  "--fine-behind)")
      ->capture_default_str();
  cmd->add_option("--fine-cells", fine->max_cells,
                  "A box owning more surface than this many faces of --fine-voxel is re-fused "
                  "coarser, to keep this many")
      ->capture_default_str();
}

// The per-frame steps' options: the colour snap (labels/colour_snap.h), the specks
// (labels/mask_islands.h), the pose fitness a frame
// needs, the depth check.
void AddFrameOptions(CLI::App* cmd, LabelOptions* o) {
  cmd->add_option("--colour-snap", o->colour_snap.band_px,
                  "Move each outline onto the colour frame's edges within this many pixels (reads "
                  "every colour frame; 0 = off)")
      ->capture_default_str();
  cmd->add_option("--colour-snap-radius", o->colour_snap.radius_px,
                  "The colour snap's window radius, pixels")
      ->capture_default_str();
  cmd->add_option("--colour-snap-contrast", o->colour_snap.min_contrast,
                  "The colour snap moves a pixel only where the object's and the background's "
                  "mean colours differ by this much (RGB distance, colour in 0..1)")
      ->capture_default_str();
  cmd->add_flag(
      "--no-snap-between-objects", [o](int64_t) { o->colour_snap.between_objects = false; },
      "The colour snap leaves outlines between two objects as the geometry drew them");
  cmd->add_option("--speck-pixels", o->specks.min_pixels,
                  "A piece of an object's mask apart from the rest and smaller than this many "
                  "pixels goes to what surrounds it (0 = keep every piece)")
      ->capture_default_str();
  cmd->add_option("--speck-fraction", o->specks.min_fraction,
                  "A piece smaller than this share of the object's visible pixels is a speck too "
                  "(0 = --speck-pixels alone)")
      ->capture_default_str();
  cmd->add_option("--min-fitness", o->min_fitness,
                  "Drop frames whose pose fitness in integrate_report.json is below this")
      ->capture_default_str();
  cmd->add_option("--depth-check", o->depth_check_m,
                  "Clear labelled pixels where the frame's depth is nearer than the mesh by more "
                  "than this many metres (0 = off)")
      ->capture_default_str();
}

}  // namespace

void AddLabelCommand(CLI::App& app) {
  struct Args {
    std::vector<std::string> paths;
    std::string annotations;
    std::string frames;
    LabelOptions options;
    bool no_support = false;
    bool no_refine = false;
    std::string ownership = "surface";
  };
  auto args = std::make_shared<Args>();
  LabelOptions& o = args->options;
  CLI::App* cmd = app.add_subcommand(
      "label",
      "Project the 3D annotations into every colour frame: labels/instance, semantic, bbox_2d, "
      "bbox_3d, keypoints (FORMATS.md section 4)");
  cmd->add_option("scenes", args->paths, "Integrated scene folders, or dataset folders of them")
      ->required();
  cmd->add_option("--annotations", args->annotations,
                  "Annotation file (default <scene>/annotations.json; one scene only)");
  cmd->add_option("--frames", args->frames, "Frames to label, e.g. 0-99,150 (default all)");
  cmd->add_option("--every", o.every, "Label every N-th frame")->capture_default_str();
  cmd->add_option("--mesh", o.mesh,
                  "Label this mesh (PLY, world frame) instead of scene/integrated.ply");
  cmd->add_flag("--paper-rule", o.paper_rule,
                "Label as the paper's method does, for comparison: a triangle with two of its "
                "three vertices in a box is that box's, no support removal, no re-fusion");
  AddOwnershipOptions(cmd, &o, &args->ownership);
  cmd->add_flag("--no-support-removal", args->no_support,
                "Keep floor and wall pieces inside a box as part of the object");
  AddRefineOptions(cmd, &o.fine, &args->no_refine);
  AddFrameOptions(cmd, &o);
  cmd->callback([args]() {
    LabelOptions options = args->options;
    options.ownership = args->ownership == "box" ? LabelOptions::Ownership::kBox
                                                 : LabelOptions::Ownership::kSurface;
    options.remove_support = !args->no_support && !options.paper_rule;
    options.refine = !args->no_refine && !options.paper_rule;
    if (!args->frames.empty()) options.frames = ParseFrameList(args->frames, "--frames");
    ValidateOptions(options, {{"every", "--every"},
                              {"min_fitness", "--min-fitness"},
                              {"depth_check_m", "--depth-check"},
                              {"fine.voxel_size", "--fine-voxel"},
                              {"fine.max_cells", "--fine-cells"},
                              {"fine.behind_voxels", "--fine-behind"},
                              {"fine.thin_behind_voxels", "--fine-thin-behind"},
                              {"colour_snap.band_px", "--colour-snap"},
                              {"colour_snap.radius_px", "--colour-snap-radius"},
                              {"colour_snap.min_contrast", "--colour-snap-contrast"},
                              {"specks.min_pixels", "--speck-pixels"},
                              {"specks.min_fraction", "--speck-fraction"},
                              {"reach.reach_min_m", "--reach"},
                              {"reach.reach_fraction", "--reach-fraction"},
                              {"reach.reach_max_m", "--reach-max"},
                              {"reach.concave_weight", "--crease-weight"},
                              {"reach.colour_weight", "--colour-weight"},
                              {"reach.segment_inside_fraction", "--segment-inside"},
                              {"reach.segment_level", "--segment-level"}});
    std::vector<fs::path> scenes;
    for (const std::string& path : args->paths)
      for (const fs::path& scene : ScenesIn(path)) scenes.push_back(scene);
    if (!args->annotations.empty()) {
      if (scenes.size() != 1)
        throw InputError("--annotations", "",
                         "expected one scene with an explicit annotation file");
      options.annotations = args->annotations;
    }
    for (const fs::path& scene : scenes) {
      const LabelResult r = LabelScene(scene, options);
      char line[512];
      std::snprintf(line, sizeof(line),
                    "labelled %s: %d frames (%d dropped), %lld objects; geometry %.1f s, labels "
                    "%.1f s (%.1f frames/s) -> %s",
                    scene.string().c_str(), r.frames_labelled, r.frames_dropped, r.objects,
                    r.seconds_geometry, r.seconds_labels,
                    r.seconds_labels > 0 ? r.frames_labelled / r.seconds_labels : 0.0,
                    SceneLayout(scene).LabelsDir().string().c_str());
      LogInfo(line);
    }
  });
}

}  // namespace scenelabel::cli
