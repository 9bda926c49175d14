# The plug-in interface (evaluator.h, user potentials), parameter ownership,
# create-time messages, the error record; the mobility cache's settings and
# reuse near contact (owned with lib/mobility/mobility.c and lib/stepper/mobility_cache.c).
hf_add_unit_test(plugin test_plugin.c)
hf_add_unit_test(mobility_cache test_mobility_cache.c)
