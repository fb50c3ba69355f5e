# The gap diagnosis's data layer: formats parsed from text and from examples/gap/formats (tests run in the source
# root), curve features against closed forms, statistics against hand-worked values.
stalklab_add_test(test_gap_data SOURCES test_dataset.cpp test_features.cpp test_stats.cpp LIBS stalklab::gap)
# The diagnosis on surrogates of known responses (no engine runs) and the blind test's key commitment.
stalklab_add_test(test_gap_diagnose SOURCES test_diagnose.cpp LIBS stalklab::gap)
# The blind test end to end on a small specimen (engine runs, about a minute on 2 cores).
stalklab_add_test(test_gap_blindtest SOURCES test_blindtest.cpp LIBS stalklab::gap LABELS gap)
