"""What a person looks at: the HTML report (:mod:`.html`) and the meshcat scenes (:mod:`.scene`).

The submodules are imported on demand: matplotlib and meshcat load only when a
report or a scene is made.
"""
