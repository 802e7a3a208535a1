//! File input and output: Gmsh meshes, VTK results (the only modules that touch files).

pub mod gmsh;
mod gmsh_shell;
pub mod vtk;
