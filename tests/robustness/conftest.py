from tests.robustness.helpers import bad_bags  # noqa: F401  (fixture)
