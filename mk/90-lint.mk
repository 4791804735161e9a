# Style and static analysis run as part of `make test`.
TEST_SUITES += lint
