"""Size limits on everything gaitstudio reads from outside: files and uploads.

One place for the bounds that keep a hostile or careless input from taking
unbounded time or memory; each is checked before the heavy work it guards
(reading, parsing, validating). ``docs/formats.md`` and
``docs/robot-format.md`` list them for users.
"""

from __future__ import annotations

MAX_YAML_BYTES = 1_000_000
"""A gait file or robot.yaml larger than this [bytes] is refused unparsed."""
MAX_NUMBER_DIGITS = 100
"""A YAML integer or float written with more characters than this is refused."""
MAX_KEYFRAMES = 100
"""A gait has at most this many keyframes (rows of ``keyframes``)."""
MAX_LEGS = 24
"""A gait or a robot has at most this many legs (the stability search tries
2^N leg arrangements)."""
MAX_URDF_BYTES = 4_000_000
"""A URDF larger than this [bytes] is refused before parsing."""
MAX_URDF_ELEMENTS = 50_000
"""A URDF with more XML elements than this is refused while it is parsed."""
MAX_MESH_BYTES = 20_000_000
"""A mesh file a URDF names may be at most this large [bytes]."""
MAX_MESHES_BYTES = 100_000_000
"""All the files a URDF names may be at most this large together [bytes]."""
MAX_UPLOAD_BYTES = 1_000_000
"""The web app refuses an upload (Import YAML) declared or sent larger than this [bytes]."""
MAX_UPLOADS_IN_FLIGHT = 4
"""At most this many unfinished uploads per browser connection."""
MAX_FRAME_BYTES = 2_000_000
"""The web app's websocket refuses a frame (one message) larger than this [bytes]."""
