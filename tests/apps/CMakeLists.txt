stalklab_add_test(test_process_pool SOURCES test_process_pool.cpp test_sweep.cpp test_compare.cpp test_output.cpp
                  LIBS stalklab::runner)
stalklab_add_test(test_cli SOURCES test_cli.cpp LIBS stalklab::cli)
