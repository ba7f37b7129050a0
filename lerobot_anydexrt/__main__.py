import sys

from lerobot_anydexrt.cli import main

sys.exit(main())
