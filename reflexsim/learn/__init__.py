"""Learning which objects are hot from images and the reflex's pain events (paper, Sec. IV).

Modules
-------
scenes
    Procedural stove-top scenes: plates with a thermal history and a graded glow (PNG + JSON).
detect
    HSV segmentation of the green block markers into boxes and grasp points.
pain
    The pain label: a grasp of limited duration simulated on the board (batched through
    :mod:`reflexsim.vector`); the reflex firing within the contact is the label.
features, classifier
    The thin numpy hot-object detector behind the :class:`~.classifier.HotDetector` protocol
    (the colour of what an object stands on, or a scale pyramid of colour contrasts; latency
    levels from when the reflex fired; ``.npz`` model files).
augment
    Table I data augmentation.
loop
    Algorithm 1, the epsilon-greedy iterative learning process.
heatmap
    The "thought experiment" heatmap and its IoU against the hot mask.
plots
    Figs. 7, 8 and 9, and the many-seed figure.
evaluate
    The detector against the board: agreement on held-out grasps, the learned boundary.
seeds
    Many learning runs on any ``concurrent.futures`` executor (Dask included).

The learner (:class:`~.loop.Learner`) only ever sees images, detections and pain labels (with
when the reflex fired, for a grasp that hurt); the
ground truth of a scene is read by the pick executor (to know what the gripper touches and how
hot it is) and by the evaluation metrics, never by the learner.
"""

__all__: list[str] = []
