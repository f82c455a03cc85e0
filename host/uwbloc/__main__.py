import sys

from uwbloc.cli.main import main

sys.exit(main())
