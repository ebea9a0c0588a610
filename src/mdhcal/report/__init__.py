"""What a person looks at: the HTML report (:mod:`.html`) and the meshcat scenes (:mod:`.scene`).

The submodules are imported on demand: meshcat loads only when a scene is made
(the report draws its charts as SVG and needs no matplotlib).
"""
