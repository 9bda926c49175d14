# The command-line tool, driven as a user would (through a shell), and its
# positions reader directly.
hf_add_unit_test(cli test_cli.c)
target_compile_definitions(test_cli PRIVATE HF_CLI="$<TARGET_FILE:hydrofiber_cli>")
target_link_libraries(test_cli PRIVATE hf_cli_support)
add_dependencies(test_cli hydrofiber_cli)

# hydrofiber run --checkpoint-every / --resume: killed with SIGKILL after a
# checkpoint, resumed, the outputs byte-identical to an uninterrupted run.
hf_add_unit_test(cli_checkpoint test_cli_checkpoint.c LABELS cli)
target_compile_definitions(test_cli_checkpoint PRIVATE HF_CLI="$<TARGET_FILE:hydrofiber_cli>")
add_dependencies(test_cli_checkpoint hydrofiber_cli)

# hydrofiber demo's figures: symbols, the model in the titles, coinciding curves
# marked, gnuplot without a shell (an output folder with a space and a quote).
add_test(NAME cli_demo_figures COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/demo_figures.sh $<TARGET_FILE:hydrofiber_cli>)
set_tests_properties(cli_demo_figures PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1" LABELS "cli" TIMEOUT 120 SKIP_RETURN_CODE 77)
