"""``python -m sb3_mqlc.cli``: the same as the ``sb3-mqlc`` command."""

from sb3_mqlc.cli import main

main()
