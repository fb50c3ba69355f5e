# The gap diagnosis's data layer: formats parsed from text and from examples/gap/formats (tests run in the source
# root), curve features against closed forms, statistics against hand-worked values.
stalklab_add_test(test_gap_data SOURCES test_dataset.cpp test_features.cpp test_stats.cpp LIBS stalklab::gap)
