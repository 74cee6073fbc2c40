import os

os.environ.setdefault("SLAMNAV_PROFILE", "quick")
