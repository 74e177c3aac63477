# conda-forge route (HPC clusters, macOS, users who already run FEniCSx from conda):
#   conda env create -f environment.yml && conda activate fdcoupling && pip install -e . --no-deps
name: fdcoupling
channels:
  - conda-forge
dependencies:
  - python>=3.12
  - fenics-dolfinx=0.11
  - petsc4py
  - mpich
  - mpi4py
  - python-gmsh
  - numpy
  - scipy
  - numba
  - matplotlib
  - meshio
  - tqdm
  - pytest
