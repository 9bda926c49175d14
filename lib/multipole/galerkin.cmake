# Galerkin multipole mobility (no lubrication): sources relative to lib/.
list(APPEND HF_SOURCES
  multipole/cells.c
  multipole/galerkin.c
  multipole/galerkin_coax.c
  multipole/galerkin_far.c
  multipole/galerkin_matfree.c
  multipole/galerkin_sph.c
  multipole/laplace.c)
