"""Robots at once: the turns table, and the robot that last wrote a policy.

Revision 0003, after 0002 (the web app's tables). Each completed turn of a session is a row of
``turns``, written in the transaction that updates the resident's policy, so
that several robots of one resident never lose a turn and every turn names its robot.
"""

import sqlalchemy as sa
from alembic import op

revision = "0003"
down_revision = "0002"
branch_labels = None
depends_on = None


def upgrade() -> None:
    with op.batch_alter_table("policies") as batch:
        batch.add_column(sa.Column("robot", sa.String(length=255), nullable=True))
    op.create_table(
        "turns",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("user", sa.String(length=255), nullable=False),
        sa.Column("activity", sa.String(length=255), nullable=False),
        sa.Column("robot", sa.String(length=255), nullable=True),
        sa.Column("session", sa.String(length=64), nullable=False),
        sa.Column("number", sa.Integer(), nullable=False),
        sa.Column("state", sa.Integer(), nullable=False),
        sa.Column("action", sa.Integer(), nullable=False),
        sa.Column("reward", sa.Double(), nullable=False),
        sa.Column("next_state", sa.Integer(), nullable=False),
        sa.Column("done", sa.Boolean(), nullable=False),
        sa.Column("created", sa.DateTime(timezone=True), nullable=False),
        sa.CheckConstraint("number >= 1", name="ck_turn_number"),
        sa.PrimaryKeyConstraint("id"),
    )
    op.create_index("ix_turns_user_activity", "turns", ["user", "activity"], unique=False)
    op.create_index(op.f("ix_turns_session"), "turns", ["session"], unique=False)


def downgrade() -> None:
    op.drop_table("turns")
    with op.batch_alter_table("policies") as batch:
        batch.drop_column("robot")
