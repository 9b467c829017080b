# Layers, each linking only the ones below it (see docs/architecture.md):
# util -> geometry -> io -> render -> {importers, recon -> labels, synth, export} -> cli;
# batch (above importers and io) runs the other stages through the CLI's own commands.
add_subdirectory(util)
add_subdirectory(geometry)
add_subdirectory(io)
add_subdirectory(render)
add_subdirectory(segment)
add_subdirectory(importers)
add_subdirectory(recon)
add_subdirectory(labels)
add_subdirectory(export)
add_subdirectory(synth)
add_subdirectory(studio)
add_subdirectory(batch)
add_subdirectory(cli)
