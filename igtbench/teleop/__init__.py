"""Live shared control in the browser (``igtbench teleop``) and the user study with people.

- :mod:`.session`: the live loop's state (world, controller, pose, inputs), no web code;
- :mod:`.protocol`: validation of the page's messages;
- :mod:`.drive`: free driving (reset, pause, drives recorded with ``--out``);
- :mod:`.study`: the paper's protocol with a person (targets, counterbalanced A/B, recording);
- :mod:`.record`: a live run on disk, in the format of ``igtbench simulate``;
- :mod:`.server`: the web layer (``websockets``: static page + one websocket);
- :mod:`.app`: what the command line calls.
"""
