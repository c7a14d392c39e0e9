"""What the book needs on top of the experiment: ours beside the paper and Section V's claims
(:mod:`.compare`, :mod:`.claims`), one generator per paper figure (:mod:`.figures`), drawing
(:mod:`.plotting`), and the teaching code of chapters 2 and 4 (:mod:`.mdp`, :mod:`.lemma`)."""
