# Sources of the stiff stepper and the force Jacobian (owned with lib/stepper).
list(APPEND HF_SOURCES
  core/jacobian.c
  stepper/rosenbrock.c
  stepper/mobility_cache.c
  stepper/pair_search.c
)
# Checkpoints of the stepper state (save, load).
list(APPEND HF_SOURCES stepper/checkpoint.c)
