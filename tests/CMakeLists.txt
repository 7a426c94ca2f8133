# Integration, end-to-end and contract tests; benchmarks in bench/.
add_subdirectory(contract)
