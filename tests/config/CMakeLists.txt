stalklab_add_test(test_config_reader SOURCES test_config_reader.cpp LIBS stalklab::config)
