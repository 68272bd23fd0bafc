"""Collection settings for the whole repository (tests, doctests, notebooks)."""

import formation

# The old module names of moved rooms warn on import (DeprecationWarning, an error in the test
# configuration): their doctests are their new rooms'.
collect_ignore = [f"formation/{name}.py" for name in formation._MOVED]
