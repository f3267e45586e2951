"""``python -m placelab.ros --ros-args -p model:=model.skops``"""

import sys

from placelab.ros.node import main

sys.exit(main())
