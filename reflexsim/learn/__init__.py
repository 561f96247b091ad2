"""Learning which objects are hot from images and the reflex's pain events (paper, Sec. IV).

Modules
-------
scenes
    Procedural stove-top scenes with ground truth and a per-pixel hot mask (PNG + JSON).
detect
    HSV segmentation of the green block markers into boxes and grasp points.
pain
    The pain label: a pick runs the reflex board simulation; ``reflex.fired`` is the label.
features, classifier
    The thin numpy hot-object detector behind the :class:`~.classifier.HotDetector` protocol.
augment
    Table I data augmentation.
loop
    Algorithm 1, the epsilon-greedy iterative learning process.
heatmap
    The "thought experiment" heatmap and its IoU against the hot mask.
plots
    Figs. 7, 8 and 9.

The learner (:class:`~.loop.Learner`) only ever sees images, detections and pain labels; the
ground truth of a scene is read by the pick executor (to know what the gripper touches) and by
the evaluation metrics, never by the learner.
"""

__all__: list[str] = []
