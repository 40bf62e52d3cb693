"""`python -m biax ...`: the biax command of a pip-installed biax (see biax._cli)."""
import sys

from biax._cli import main

sys.exit(main())
