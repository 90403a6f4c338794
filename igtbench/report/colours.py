"""The links' colours, shared by the figures, the replay and the live page (no matplotlib here:
the live server imports it on its event loop)."""

LINK_COLOURS = ["#4c72b0", "#dd8452", "#55a868", "#8172b3", "#c44e52", "#937860", "#da8bc3"]
