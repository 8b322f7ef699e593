import sys

from lander.cli import main

sys.exit(main())
