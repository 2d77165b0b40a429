"""The curated zoo: at most 12 shipped agents, each with the role its model card states."""

import halfcar_gym as hg
from halfcar_gym.agents import roles


def test_every_shipped_agent_has_a_role_and_no_more_than_twelve_ship():
    shipped = hg.agents.list()
    assert shipped == sorted(roles.ROLES)
    assert len(shipped) <= roles.MAX_SHIPPED == 12
    assert hg.agents.role("lqr") is None


def test_model_cards_state_the_role():
    for name in hg.agents.list():
        card = (hg.agents._root() / name / "MODEL_CARD.md").read_text(encoding="utf-8")
        assert f"Why it ships: {hg.agents.role(name)}." in card, name
        assert "| score |" in card, name
