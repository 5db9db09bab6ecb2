"""Optional stanza backend: stanza's tokens, tags, lemmas and dependency parse in a spaCy ``Doc``.

Used only when the ``stanza`` package and its English models are present in a local directory;
nothing is downloaded.
"""

from __future__ import annotations

__all__ = ["load_stanza_language"]

import importlib.util
import logging
from pathlib import Path
from typing import Any

from nlp.errors import ModelUnavailableError

logger = logging.getLogger(__name__)


def load_stanza_language(model_dir: str | Path | None) -> Any:
    """A blank English spaCy pipeline whose tokenizer runs stanza from ``model_dir``.

    Raises
    ------
    ModelUnavailableError
        When stanza is not installed, ``model_dir`` is not given or holds no English models.
    """
    if importlib.util.find_spec("stanza") is None:
        raise ModelUnavailableError(
            "the stanza backend needs the stanza package (`pip install stanza`) and its English "
            "models in a local directory (INTERO_STANZA_DIR)"
        )
    if model_dir is None:
        raise ModelUnavailableError(
            "the stanza backend needs a local model directory (INTERO_STANZA_DIR); "
            "models are never downloaded"
        )
    root = Path(model_dir)
    if not (root / "en").is_dir():
        raise ModelUnavailableError(
            f"{root}: no stanza English models here (expected {root / 'en'}); download them on a "
            "machine with network (stanza.download('en', model_dir=...)) and copy the directory"
        )
    import spacy
    import stanza
    from spacy.tokens import Doc

    try:
        pipeline = stanza.Pipeline(
            "en",
            dir=str(root),
            processors="tokenize,pos,lemma,depparse",
            download_method=None,
            verbose=False,
        )
    except Exception as exc:  # stanza raises many kinds; wrapped once here
        raise ModelUnavailableError(f"{root}: stanza models could not be loaded: {exc}") from exc

    nlp = spacy.blank("en")

    class _StanzaTokenizer:
        def __init__(self, vocab: Any) -> None:
            self.vocab = vocab

        def __call__(self, text: str) -> Any:
            parsed = pipeline(text)
            words: list[str] = []
            spaces: list[bool] = []
            heads: list[int] = []
            deps: list[str] = []
            tags: list[str] = []
            pos: list[str] = []
            lemmas: list[str] = []
            sent_starts: list[bool | int | None] = []
            for sent in parsed.sentences:
                base = len(words)
                for i, w in enumerate(sent.words):
                    words.append(w.text)
                    heads.append(base + w.head - 1 if w.head > 0 else base + i)
                    deps.append("ROOT" if w.head == 0 else str(w.deprel).split(":")[0])
                    tags.append(w.xpos or "")
                    pos.append(w.upos or "X")
                    lemmas.append(w.lemma or w.text)
                    sent_starts.append(i == 0)
            # Spaces: re-find each word in the text to know what follows it.
            cursor = 0
            for w in words:
                at = text.find(w, cursor)
                end = (at if at >= 0 else cursor) + len(w)
                cursor = end
                spaces.append(end < len(text) and text[end].isspace())
            return Doc(
                self.vocab,
                words=words,
                spaces=spaces,
                heads=heads,
                deps=deps,
                tags=tags,
                pos=pos,
                lemmas=lemmas,
                sent_starts=sent_starts,
            )

    nlp.tokenizer = _StanzaTokenizer(nlp.vocab)
    logger.debug("loaded stanza models from %s", root)
    return nlp
