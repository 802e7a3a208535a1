//! File input and output: Gmsh meshes, VTK results, structure case files.
