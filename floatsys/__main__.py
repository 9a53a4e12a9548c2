import sys

from floatsys.cli import main

sys.exit(main())
